"""Calibration tables a user may give (model.rates): a strict schema, bounded values and axes that
must cover the scene; hypothesis mutates the shipped table, truncates it and makes it hostile, and
every outcome is a table read as it is or one SceneError line, never another exception."""
import copy
import json

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from viscogym.simulation import load_scene
from viscogym.simulation.rates import check_covers, read_table, shipped_dir
from viscogym.simulation.scene import SceneError

SHIPPED = json.loads((shipped_dir() / "viscotaxis.json").read_text())
FUZZ = settings(max_examples=120, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
HOSTILE = st.one_of(st.none(), st.booleans(), st.integers(-10**30, 10**30), st.floats(allow_nan=True),
                    st.text(max_size=8), st.lists(st.integers(), max_size=3), st.just(1e300), st.just(-1e308),
                    st.just(1e-300), st.just(21.7), st.just("30"), st.just([[1e300] * 21] * 17))
PATHS = [("c0", "min"), ("c0", "step"), ("c0", "count"), ("log10_sp4", "min"), ("log10_sp4", "step"),
         ("log10_sp4", "count"), ("flagellum", "beads"), ("flagellum", "stiffness"), ("speed",), ("omega1",),
         ("format",), ("version",), ("flagellum",), ("c0",)]


def _write(tmp_path, data) -> str:
    path = tmp_path / "t.json"
    path.write_text(json.dumps(data) if not isinstance(data, bytes) else "")
    if isinstance(data, bytes):
        path.write_bytes(data)
    return str(path)


def _outcome(path):
    try:
        return read_table(path)
    except SceneError as err:
        assert "\n" not in str(err) and "model.rates" in str(err)
        return None


@FUZZ
@given(where=st.sampled_from(PATHS), value=HOSTILE)
def test_a_mutated_table_is_read_or_refused_in_one_line(tmp_path_factory, where, value):
    data = copy.deepcopy(SHIPPED)
    node = data
    for key in where[:-1]:
        node = node[key]
    node[where[-1]] = value
    _outcome(_write(tmp_path_factory.mktemp("t"), data))


@FUZZ
@given(cut=st.integers(0, 4000))
def test_a_truncated_table_is_refused_in_one_line(tmp_path_factory, cut):
    raw = json.dumps(SHIPPED).encode()[:cut]
    assert _outcome(_write(tmp_path_factory.mktemp("t"), raw)) is None


@pytest.mark.bad_input(
    'a rate table with a count of 21.7, a step `true`, beads `"30"`, a speed of 1e300, rates written as '
    'strings or `true`, negative speeds, axes that do '
    'not cover the scene (C0 min 1e308, a log10 Sp^4 step of 1e-300), truncated, or any of '
    "hypothesis' mutations of the shipped table",
    '`model.rates`',
    '`SceneError` in one line: the key, the value, the allowed range',
    section='files',
    also=('tests/reliability/test_rate_tables.py::test_a_mutated_table_is_read_or_refused_in_one_line', 'tests/reliability/test_rate_tables.py::test_a_truncated_table_is_refused_in_one_line'))
@pytest.mark.parametrize("where, value, words", [
    (("c0", "count"), 21.7, "c0.count"),
    (("c0", "step"), True, "c0.step"),
    (("flagellum", "beads"), "30", "flagellum.beads"),
    (("speed",), [[1e300] * 21] * 17, "speed reaches 1e+300"),
    (("omega0",), [["0.001"] * 21] * 17, "omega0: expected 17 rows of 21 JSON numbers"),
    (("speed",), [[True] * 21] * 17, "speed: expected 17 rows of 21 JSON numbers"),
    (("speed",), [[-0.1] * 21] * 17, "speed reaches -0.1 L per beat; allowed: >= 0"),
    (("c0", "min"), 1e308, "c0.min"),
    (("log10_sp4", "step"), 1e-300, None),
])
def test_the_reviews_hostile_tables_are_refused_or_do_not_cover_the_scene(tmp_path, where, value, words):
    data = copy.deepcopy(SHIPPED)
    node = data
    for key in where[:-1]:
        node = node[key]
    node[where[-1]] = value
    path = _write(tmp_path, data)
    scene = load_scene("viscotaxis", [f"model.rates={path}", "model.kind=spp"])
    with pytest.raises(SceneError) as err:
        check_covers(read_table(path), scene, "model.rates")
    assert "\n" not in str(err.value)
    if words:
        assert words in str(err.value)
    else:                              # a step of 1e-300 is valid, but its axis covers no scene
        assert "log10 Sp^4 axis spans" in str(err.value)


def test_the_shipped_tables_cover_every_shipped_scene_of_their_flagellum():
    from viscogym.simulation.rates import find_table
    from viscogym.simulation.scene import shipped_scenes

    for name in shipped_scenes():
        find_table(load_scene(name, ["model.kind=spp"]))      # raises if its table does not cover it
