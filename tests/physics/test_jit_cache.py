"""The kernels' cache follows every source file of the physics folder, not only a function's own
(numba's rule), so that a change to one file cannot leave another file's cached kernel running
the old code (viscogym.physics.jit.refresh_cache)."""
from viscogym.physics.jit import CACHE_STAMP, refresh_cache


def _folder(tmp_path):
    (tmp_path / "implicit.py").write_text("START_SUBSTEPS = 8\n")
    (tmp_path / "batched.py").write_text("from implicit import START_SUBSTEPS\n")
    cache = tmp_path / "__pycache__"
    cache.mkdir()
    return cache


def test_a_change_to_any_source_drops_every_cached_kernel(tmp_path):
    cache = _folder(tmp_path)
    assert refresh_cache(tmp_path) is False and (cache / CACHE_STAMP).is_file()   # first sight: recorded
    (cache / "batched.step-1.py311.nbi").write_text("index")
    (cache / "batched.step-1.py311.1.nbc").write_text("code")
    (cache / "batched.cpython-311.pyc").write_text("bytecode")
    assert refresh_cache(tmp_path) is False                     # unchanged sources: caches kept
    assert (cache / "batched.step-1.py311.nbi").exists()
    (tmp_path / "implicit.py").write_text("START_SUBSTEPS = 16\n")   # batched.py itself unchanged
    assert refresh_cache(tmp_path) is True
    assert not list(cache.glob("*.nb?")) and (cache / "batched.cpython-311.pyc").exists()
    assert refresh_cache(tmp_path) is False                     # the new digest is recorded


def test_the_physics_folder_records_its_digest():
    from pathlib import Path

    import viscogym.physics.jit as jit

    stamp = Path(jit.__file__).resolve().parent / "__pycache__" / CACHE_STAMP
    assert stamp.is_file() and len(stamp.read_text()) == 64
