"""The command line: one protocol for every command, every documented option reachable, exit statuses."""
import argparse
import json
import sys

import pytest

from viscogym import cli
from viscogym.simulation import shipped_scenes


@pytest.mark.parametrize("name", cli.COMMANDS)
def test_every_command_has_the_protocol(name):
    mod = cli.command(name)
    assert isinstance(mod.HELP, str) and mod.HELP and "\n" not in mod.HELP
    parser = argparse.ArgumentParser()
    mod.add_arguments(parser)
    assert callable(mod.run)


def test_help_lists_every_command(capsys):
    with pytest.raises(SystemExit) as exc:
        cli.main(["--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    for name in cli.COMMANDS:
        assert name in out


def test_bench_options_are_reachable():
    parser = cli.build_parser()
    args = parser.parse_args(["bench", "env", "--env", "ViscotaxisPaper-v0", "--episodes", "16", "--beats", "3",
                              "--beads", "10", "--quick", "--json"])
    assert (args.target, args.env, args.episodes, args.beats, args.beads, args.quick, args.json) == (
        "env", "ViscotaxisPaper-v0", 16, 3, 10, True, True)
    args = parser.parse_args(["bench"])
    assert args.target == "physics"


@pytest.mark.bad_input(
    'options of one command given to another (`bench --episodes`)',
    'CLI',
    'exit 2: which command they belong to',
    section='commands',
    also=('tests/reliability/test_bad_input.py::test_bad_command_options_are_one_line_errors_with_status_2',))
def test_env_options_of_the_physics_bench_are_one_line_errors(capsys):
    assert cli.main(["bench", "--episodes", "3"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "--episodes" in err and "bench env" in err


def test_bench_env_quick_runs(capsys):
    assert cli.main(["bench", "env", "--quick", "--episodes", "16", "--beats", "2", "--beads", "10", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    rows = out["configurations"]
    assert [r["num_envs"] for r in rows] == [1, 16]
    assert all(r["beats"] == 32 and r["beats_per_s"] > 0 for r in rows)
    against = out["default_against_earlier"]          # the default against 0.1.0's path, 1 and 64 swimmers
    assert [r["swimmers"] for r in against] == [1, 64]
    assert all(r["ratio"] > 0 and r["default"] > 0 and r["earlier"] > 0 for r in against)


def test_passive_writes_into_out(tmp_path, capsys):
    status = cli.main(["passive", "--out", str(tmp_path), "--angles", "2", "--alphas", "0.4", "--beats", "4",
                       "--beads", "10"])
    assert status in (0, 1)           # the verdict at N = 10 is tested in tests/envs; here: the files
    assert (tmp_path / "passive-omega.png").stat().st_size > 1000
    lines = (tmp_path / "passive.csv").read_text().splitlines()
    assert lines[0].startswith("alpha,theta0") and len(lines) == 3


def test_scenes_lists_every_shipped_scene(capsys):
    assert cli.main(["scenes"]) == 0
    out = capsys.readouterr().out
    assert [line.split()[0] for line in out.splitlines()] == shipped_scenes()


@pytest.mark.bad_input(
    'a scene path that does not exist',
    '`viscogym measure SCENE`',
    '`SceneError` listing the shipped scenes',
    section='scenes')
def test_unknown_scene_is_a_one_line_error(capsys):
    assert cli.main(["measure", "no-such-scene"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no-such-scene" in err and "shipped:" in err


def test_passive_out_that_is_a_file_is_refused_before_the_run(tmp_path, capsys):
    afile = tmp_path / "results"
    afile.write_text("not a folder")
    assert cli.main(["passive", "--out", str(afile), "--angles", "2", "--beats", "4"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--out" in err[0] and "is a file" in err[0]
    assert afile.read_text() == "not a folder"


def _wait_until_numpy_is_loading(pid: int) -> None:
    """Until numpy's extension is mapped into process pid (Linux): the package's own code runs by
    then (Python's start-up before it is outside any program's control)."""
    import time
    from pathlib import Path

    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        try:
            if "numpy" in Path(f"/proc/{pid}/maps").read_text():
                return
        except OSError:          # the process is gone
            return
        time.sleep(0.005)


@pytest.mark.bad_input(
    'Ctrl-C during a command, also while the package still loads',
    'CLI',
    'one line "interrupted", exit status 130, within about a second (long runs advance in chunks of '
    'about half a second of one core)',
    section='commands',
    also=('tests/reliability/test_bad_input.py::test_ctrl_c_stops_a_long_measure_within_seconds_with_status_130',))
@pytest.mark.slow
@pytest.mark.parametrize("delay", [0.0, 0.2, 0.5, 0.8, 1.2])
def test_ctrl_c_at_any_moment_of_start_up_is_one_line(delay):
    """SIGINT while the package still imports numpy, numba and gymnasium, during the command, or
    while the interpreter shuts down: one line and 130 (or, once the command is done, 0)."""
    import signal
    import subprocess
    import time

    proc = subprocess.Popen([sys.executable, "-m", "viscogym", "scenes"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    _wait_until_numpy_is_loading(proc.pid)
    time.sleep(delay)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode in (0, 130), err
    if proc.returncode == 130:
        assert err.strip().splitlines() == [err.strip()] and "interrupted" in err


def test_the_version_is_the_one_pyproject_declares(capsys):
    """One version: viscogym.utils.version, which the package, --version and the calibration
    tables' provenance read, equals pyproject.toml's."""
    import tomllib
    from pathlib import Path

    import viscogym
    from viscogym.utils.version import VERSION

    declared = tomllib.loads((Path(__file__).resolve().parents[2] / "pyproject.toml").read_text())["project"]["version"]
    assert VERSION == declared == viscogym.__version__
    with pytest.raises(SystemExit):
        cli.main(["--version"])
    assert capsys.readouterr().out.strip() == f"viscogym {declared}"
