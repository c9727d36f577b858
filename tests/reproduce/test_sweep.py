"""The sweep engine (viscogym.sweep) on its two backends, and ``viscogym reproduce`` end to end.

The Ray tests start a real local Ray (2 CPUs, no dashboard) once for the module and shut it down
after. The sweep points are cheap simulations (N = 12, 4 beats, one start angle each) run by the
reproduction's own sweep function, so both backends execute exactly the production code path.
"""
from __future__ import annotations

import json
import math
import warnings

import numpy as np
import pytest

from viscogym.reproduce.tasks import run_point
from viscogym.reproduce.sweep import ResultsFile, SweepError, plain, point_key, run_points_serially, run_sweep

ray = pytest.importorskip("ray")

POINTS = [{"task": "angles", "n": 12, "thetas": [th], "beats": 4, "transient": 1,
           "over": {"field.kind": "comoving", "field.alpha": 0.4}} for th in (0.0, 0.5, 1.0, 1.5)]


@pytest.fixture(scope="module")
def ray_session():
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


def _lines(path) -> list[dict]:
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def test_point_key_is_stable_and_order_free():
    a = {"task": "angles", "n": 12, "over": {"field.alpha": 0.4, "field.kind": "comoving"}}
    b = {"over": {"field.kind": "comoving", "field.alpha": np.float64(0.4)}, "n": np.int64(12), "task": "angles"}
    assert point_key(a) == point_key(b)
    assert point_key(a) != point_key({**a, "n": 13})
    assert len(point_key(a)) == 40


def test_plain_gives_json_types():
    out = plain({"x": np.float64(1.5), "v": np.arange(3), "t": (1, 2.0), "bad": float("nan"), "ok": np.bool_(True)})
    assert out == {"x": 1.5, "v": [0, 1, 2], "t": [1, 2.0], "bad": None, "ok": True}
    assert type(out["x"]) is float and type(out["v"][0]) is int
    with pytest.raises(TypeError):
        plain({"x": object()})


def test_local_and_ray_give_bit_identical_results(tmp_path, ray_session):
    local = run_sweep(run_point, POINTS, backend="local", workers=2, results_path=tmp_path / "local.jsonl",
                      progress=False)
    on_ray = run_sweep(run_point, POINTS, backend="ray", results_path=tmp_path / "ray.jsonl", progress=False)
    here = run_points_serially(run_point, POINTS)
    assert local.computed == on_ray.computed == len(POINTS)
    # bit-identical: the JSON text (shortest round-trip float repr) and every float's bits
    assert json.dumps(local, sort_keys=True) == json.dumps(on_ray, sort_keys=True) == json.dumps(here, sort_keys=True)
    for a, b in zip(local, on_ray):
        for key in ("omega", "theta_mid", "speed", "amplitude"):
            assert np.array_equal(np.array(a[key]).view(np.uint64), np.array(b[key]).view(np.uint64))
    # results come back in input order, whatever order they completed in
    assert [r["theta0"][0] for r in local] == [p["thetas"][0] for p in POINTS]
    assert all(math.isfinite(r["omega"][0]) and r["omega"][0] != 0.0 for r in local)
    # a rerun reads every point back from the file, bit for bit
    again = run_sweep(run_point, POINTS, backend="ray", results_path=tmp_path / "ray.jsonl", progress=False)
    assert again.computed == 0 and again.reused == len(POINTS)
    assert json.dumps(again, sort_keys=True) == json.dumps(on_ray, sort_keys=True)


class _Stop(Exception):
    pass


@pytest.mark.parametrize("backend", ["local", "ray"])
def test_interrupted_sweep_recomputes_only_missing_points(tmp_path, backend, request):
    if backend == "ray":
        request.getfixturevalue("ray_session")
    path = tmp_path / "sweep.jsonl"
    done = []

    def interrupt_after_two(point, result):
        done.append(point)
        if len(done) == 2:
            raise _Stop

    with pytest.raises(_Stop):
        run_sweep(run_point, POINTS, backend=backend, workers=2, results_path=path, on_result=interrupt_after_two,
                  progress=False)
    stored = _lines(path)
    assert len(stored) == 2
    assert {r["key"] for r in stored} == {point_key(p) for p in done}

    if backend == "ray":      # resume in a new Ray session, as a new process would (see the sweep docstring)
        ray.shutdown()
        ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    resumed = run_sweep(run_point, POINTS, backend=backend, workers=2, results_path=path, progress=False)
    assert (resumed.computed, resumed.reused) == (2, 2)
    stored = _lines(path)
    assert len(stored) == 4 and len({r["key"] for r in stored}) == 4   # each point computed exactly once
    assert json.dumps(resumed, sort_keys=True) == json.dumps(run_points_serially(run_point, POINTS), sort_keys=True)


def test_results_file_survives_a_torn_line(tmp_path):
    path = tmp_path / "s.jsonl"
    store = ResultsFile(path, "m:f")
    store.append("k1", {"a": 1}, {"y": 1.0}, 0.1)
    with open(path, "a") as fh:
        fh.write('{"key": "k2", "fn": "m:f", "poi')          # killed in the middle of a write
    with pytest.warns(RuntimeWarning, match="unreadable"):
        assert store.load() == {"k1": {"y": 1.0}}
    store.append("k3", {"a": 3}, {"y": 3.0}, 0.1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        assert store.load() == {"k1": {"y": 1.0}, "k3": {"y": 3.0}}
        assert ResultsFile(path, "other:fn").load() == {}        # lines of another function are ignored


def test_results_file_skips_edited_and_undecodable_lines(tmp_path):
    path = tmp_path / "s.jsonl"
    store = ResultsFile(path, "m:f")
    for key in ("k1", "k2", "k3"):
        store.append(key, {"a": key, "code": "abc"}, {"y": 1.0}, 0.1)
    lines = path.read_bytes().splitlines()
    lines[0] = lines[0].replace(b'"y":1.0', b'"y":2.0')          # an edited result
    lines[1] = lines[1].replace(b'"code":"abc"', b'"code":"abd"')  # an edited point (its code fingerprint)
    path.write_bytes(b"\n".join(lines + [b'{"key": "k4", "\xff\xfe"}']) + b"\n")   # not UTF-8
    with pytest.warns(RuntimeWarning, match=r"2 line\(s\) whose checksum does not match.* and 1 unreadable"):
        assert store.load() == {"k3": {"y": 1.0}}


def test_failing_point_names_the_point(tmp_path):
    bad = [{"task": "no-such-task", "n": 12}]
    with pytest.raises(SweepError, match="no-such-task"):
        run_sweep(run_point, bad, workers=1, results_path=tmp_path / "s.jsonl", progress=False)


def test_reproduce_quick_writes_png_and_csv(tmp_path):
    from viscogym.cli import main

    rc = main(["reproduce", "omega-alpha", "--quick", "--out", str(tmp_path), "--workers", "2", "--no-progress"])
    assert rc == 0
    png, csv = tmp_path / "omega-alpha.png", tmp_path / "omega-alpha.csv"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000
    header, *rows = csv.read_text().splitlines()
    assert "omega_tau" in header and len(rows) >= 4
    summary = (tmp_path / "summary.md").read_text()
    assert "Omega1 tau from the linear fit" in summary and (tmp_path / "summary.csv").exists()
    assert len(_lines(tmp_path / "sweep.jsonl")) == len(rows)
