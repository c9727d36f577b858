"""Fuzzing of the files a user may receive, beside scenes (test_fuzz.py) and rate tables
(test_rate_tables.py): grid files, agent metadata, hyperparameter files and sweep results files.
Hypothesis makes each kind valid, mutated, truncated and hostile; every outcome is the file read as
it is, or the one-line error its reader documents (docs/bad-input.md), never another exception.
(Checkpoint state is fuzzed beside the trainer's tests, tests/baselines/test_reliability.py.)"""
import copy
import io
import json
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from viscogym.simulation.landscapes import read_grid_file
from viscogym.simulation.scene import SceneError

ROOT = Path(__file__).resolve().parents[2]
FUZZ = settings(max_examples=60, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
HOSTILE = st.one_of(st.none(), st.booleans(), st.integers(-10**30, 10**30), st.floats(allow_nan=True),
                    st.text(max_size=8), st.lists(st.integers(), max_size=3), st.dictionaries(st.text(max_size=3),
                    st.integers(), max_size=2), st.just(1e300), st.just(21.7), st.just("8"), st.just([100000] * 2))


def _one_line(err: BaseException, *words: str) -> None:
    text = str(err)
    assert text and "\n" not in text, text
    for word in words:
        assert word in text, text


def _mutated(data, path, value):
    """A deep copy of the JSON-like ``data`` with the node at ``path`` (keys and indices) set to value."""
    data = copy.deepcopy(data)
    node = data
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    return data


def _leaf_paths(data, prefix=()):
    """Every path to a node of nested dicts and lists, leaves and branches alike."""
    out = []
    items = data.items() if isinstance(data, dict) else enumerate(data) if isinstance(data, list) else ()
    for key, value in items:
        out.append(prefix + (key,))
        out += _leaf_paths(value, prefix + (key,))
    return out


# ---------------------------------------------------------------------------------- grid files
def _grid_outcome(path: Path):
    try:
        log_eta = read_grid_file(path)
    except SceneError as err:
        _one_line(err, "field.grid_file")
        return None
    assert log_eta.ndim == 2 and np.isfinite(log_eta).all()
    return log_eta


@FUZZ
@given(arr=hnp.arrays(st.sampled_from([np.float64, np.float32, np.int64, np.uint8, np.bool_, np.complex128]),
                      hnp.array_shapes(min_dims=0, max_dims=3, min_side=0, max_side=12)))
def test_any_array_in_a_grid_file_is_read_or_refused_in_one_line(tmp_path_factory, arr):
    path = tmp_path_factory.mktemp("g") / "g.npy"
    np.save(path, arr)
    got = _grid_outcome(path)
    if got is not None:     # what is read is the array's ln, and only a 2-D positive real array is read
        assert arr.ndim == 2 and min(arr.shape) >= 4 and arr.dtype.kind in "iuf"
        np.testing.assert_array_equal(got, np.log(arr.astype(np.float64)))


@FUZZ
@given(value=st.floats(allow_nan=True, allow_infinity=True), where=st.tuples(st.integers(0, 7), st.integers(0, 7)))
def test_a_grid_with_one_hostile_node_is_refused_in_one_line(tmp_path_factory, value, where):
    eta = np.ones((8, 8))
    eta[where] = value
    path = tmp_path_factory.mktemp("g") / "g.npy"
    np.save(path, eta)
    got = _grid_outcome(path)
    assert (got is None) == (not (np.isfinite(value) and value > 0.0))


def _valid_npy() -> bytes:
    buf = io.BytesIO()
    np.save(buf, np.exp(np.linspace(-1.0, 1.0, 64)).reshape(8, 8))
    return buf.getvalue()


@pytest.mark.bad_input(
    "a `.npy` grid file truncated, with bytes of its header or data changed (numpy's header parser "
    "raises SyntaxError or TokenError there), or whose header claims more data than the file holds",
    "`field.grid_file`",
    "`SceneError` naming `field.grid_file`, before numpy allocates what the header claims",
    section="files", also=("tests/reliability/test_file_fuzz.py::test_any_array_in_a_grid_file_is_read_or_refused_in_one_line",))
@FUZZ
@given(cut=st.integers(0, len(_valid_npy()) - 1), flips=st.lists(st.tuples(st.integers(0, 400), st.integers(0, 255)),
                                                                  max_size=4))
def test_a_truncated_or_corrupted_grid_file_is_read_or_refused_in_one_line(tmp_path_factory, cut, flips):
    raw = bytearray(_valid_npy())
    for at, byte in flips:
        raw[at % len(raw)] = byte
    path = tmp_path_factory.mktemp("g") / "g.npy"
    path.write_bytes(bytes(raw[:cut]) if not flips else bytes(raw))
    got = _grid_outcome(path)
    if not flips:
        assert got is None            # every truncation is refused


def test_a_pickled_object_array_is_refused_not_unpickled(tmp_path):
    path = tmp_path / "g.npy"
    np.save(path, np.array([[object()] * 4] * 4, dtype=object), allow_pickle=True)
    assert _grid_outcome(path) is None


# ------------------------------------------------------------------------------ agent metadata
SHIPPED_META = ROOT / "baselines" / "trained" / "Viscotaxis-v0" / "seed0.json"


def _meta_outcome(path: Path):
    from baselines.metadata import check_metadata
    from viscogym.utils import files

    try:
        return check_metadata(files.read_json(path, "agent metadata"), path)
    except (ValueError, files.UserFileError) as err:      # UserFileError is one of the file reader's
        _one_line(err, str(path))
        return None


@FUZZ
@given(data=st.data(), value=HOSTILE)
def test_mutated_agent_metadata_is_read_or_refused_in_one_line(tmp_path_factory, data, value):
    pytest.importorskip("stable_baselines3")
    meta = json.loads(SHIPPED_META.read_text())
    where = data.draw(st.sampled_from(_leaf_paths(meta)))
    path = tmp_path_factory.mktemp("m") / "seed0.json"
    path.write_text(json.dumps(_mutated(meta, where, value)))
    got = _meta_outcome(path)
    if got is not None:
        assert got["env_id"] == meta["env_id"] or where != ("env_id",)


@FUZZ
@given(cut=st.integers(0, len(SHIPPED_META.read_bytes().rstrip()) - 1))
def test_truncated_agent_metadata_is_refused_in_one_line(tmp_path_factory, cut):
    pytest.importorskip("stable_baselines3")
    path = tmp_path_factory.mktemp("m") / "seed0.json"
    path.write_bytes(SHIPPED_META.read_bytes()[:cut])
    assert _meta_outcome(path) is None


# ----------------------------------------------------------------------------- hyperparameters
PPO_YML = ROOT / "baselines" / "hyperparams" / "ppo.yml"


def _config_outcome(path: Path, env_id: str = "Viscotaxis-v0"):
    from baselines import train as T

    try:
        return T.load_config(env_id, path=path)
    except SystemExit as err:
        _one_line(err)
        return None


@FUZZ
@given(cut=st.integers(0, len(PPO_YML.read_bytes())), junk=st.binary(max_size=12), at=st.integers(0, 10**6))
def test_a_damaged_hyperparameter_file_is_read_or_refused_in_one_line(tmp_path_factory, cut, junk, at):
    raw = PPO_YML.read_bytes()[:cut]
    at %= len(raw) + 1
    path = tmp_path_factory.mktemp("h") / "ppo.yml"
    path.write_bytes(raw[:at] + junk + raw[at:])
    got = _config_outcome(path)
    if got is not None:
        assert isinstance(got, dict) and got["algo"] == "ppo"


@pytest.mark.bad_input(
    "a hyperparameter file damaged anywhere, a section that is not a mapping or lacks `n_envs` or "
    "`n_timesteps`, any hostile value at any key",
    "the file of `--config` (`baselines.train`)",
    "one line naming the file and section, before a run directory exists",
    section="training", also=("tests/reliability/test_file_fuzz.py::test_a_damaged_hyperparameter_file_is_read_or_refused_in_one_line",))
@FUZZ
@given(data=st.data(), value=HOSTILE)
def test_a_hostile_hyperparameter_value_is_caught_before_a_run(tmp_path_factory, data, value):
    """A section read from the file goes through the trainer's whole check before a run directory
    exists (train.check_buildable: the keys, the numbers, a dry build of the env and the model): any
    hostile value is accepted or refused in one line."""
    import yaml

    from baselines import train as T

    sections = yaml.safe_load(PPO_YML.read_text())
    where = data.draw(st.sampled_from([p for p in _leaf_paths(sections) if p[0] == "Viscotaxis-v0"]))
    path = tmp_path_factory.mktemp("h") / "ppo.yml"
    path.write_text(yaml.safe_dump(_mutated(sections, where, value)))
    cfg = _config_outcome(path)
    if cfg is not None:
        try:
            T.check_buildable("Viscotaxis-v0", cfg, str(path))
        except SystemExit as err:
            _one_line(err)


# ------------------------------------------------------------------------- sweep results files
@FUZZ
@given(lines=st.lists(st.one_of(st.binary(max_size=40), st.just(b'{"key": "k", "result": 1}'),
                                st.just(b"[" * 5000), st.just(b'{"key": 1e999}')), max_size=6))
def test_any_results_file_content_loads_with_at_most_a_warning(tmp_path_factory, lines):
    """Each line is a result whose checksum matches, or it is skipped with one warning: never an
    exception, whatever the bytes."""
    from viscogym.reproduce.sweep import ResultsFile, line_checksum

    good = {"key": "good", "fn": "f", "point": {}, "result": [1.0], "wall_s": 0.1}
    good = json.dumps({**good, "sum": line_checksum(good)}).encode()
    path = tmp_path_factory.mktemp("s") / "sweep.jsonl"
    path.write_bytes(b"\n".join([good] + lines))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        out = ResultsFile(path, "f").load()
    assert out.get("good") == [1.0]
    assert len(caught) <= 1 and all("\n" not in str(w.message) for w in caught)
