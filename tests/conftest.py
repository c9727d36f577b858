"""Shared test set-up.

- numba's on-disk cache does not notice an edit to an inlined helper in another module, so a test
  run after a kernel edit could run stale compiled code. The tests therefore compile into a cache
  folder keyed by the fingerprint of the source of ``viscogym.physics``, ``viscogym.simulation``
  and ``viscogym.analysis`` (``.numba-cache/<fingerprint>`` at the repository root): any edit
  there starts a fresh cache. Set ``NUMBA_CACHE_DIR`` yourself to override it.
- ``@pytest.mark.slow`` marks the tests that take more than a few seconds; the README's test
  command runs them all, ``-m "not slow"`` skips them while editing.
"""
import importlib.util
import os
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _source_fingerprint() -> str:
    """viscogym.utils.fingerprint.source_fingerprint, loaded by path: importing viscogym would
    import numba before its cache folder is set."""
    spec = importlib.util.spec_from_file_location("_fingerprint", ROOT / "viscogym" / "utils" / "fingerprint.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.source_fingerprint()


if "NUMBA_CACHE_DIR" not in os.environ:
    os.environ["NUMBA_CACHE_DIR"] = str(ROOT / ".numba-cache" / _source_fingerprint())

import numba  # noqa: E402  (after NUMBA_CACHE_DIR is set)

assert numba.config.CACHE_DIR == os.environ["NUMBA_CACHE_DIR"], "numba was imported before tests/conftest.py"


def pytest_configure(config):
    """A tolerance that is not met is a failure in every test but those that ask for it
    (``pytest.warns``). Added here, not in pyproject.toml: the filter imports viscogym, which must
    come after NUMBA_CACHE_DIR is set above."""
    config.addinivalue_line("filterwarnings", "error::viscogym.simulation.tolerance.ToleranceWarning")
