"""Faults around ``viscogym reproduce``'s sweep (findings of the reliability review, each pinned here):
edited and undecodable result lines, odd files and folders, bad ``--workers``, a worker compiling
with a cold numba cache, two runs on one folder, a killed run's workers, Ray addresses that do not
answer, and random SIGINT / SIGKILL with resume.

Every run uses the tiny test grid ``smoke`` (:mod:`viscogym.reproduce.smoke`, 24 points). Runs that
must be killed are subprocesses of this repository's code (``PYTHONPATH``), the others run in-process.
"""
from __future__ import annotations

import json
import os
import random
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from viscogym.cli import main
from viscogym.reproduce.sweep import SINGLE_THREAD_ENV, _single_thread, line_checksum
from viscogym.reproduce.tasks import code_version

REPO = Path(__file__).resolve().parents[2]
ENV = {**os.environ, "PYTHONPATH": str(REPO)}
POINTS = 24


def command(out, *extra) -> list[str]:
    return [sys.executable, "-m", "viscogym", "reproduce", "smoke", "--out", str(out), "--no-progress", *extra]


def run_here(out, *extra) -> int:
    return main(["reproduce", "smoke", "--out", str(out), "--no-progress", *extra])


def stored(path: Path) -> list[dict]:
    """Every line of a results file, each of which must be JSON."""
    if not path.exists():
        return []
    return [json.loads(line) for line in path.read_bytes().splitlines() if line.strip()]


def count_lines(path: Path) -> int:
    return path.read_bytes().count(b"\n") if path.exists() else 0


def _stat(pid: int) -> list[str] | None:
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    return text[text.rindex(")") + 2:].split()   # state, ppid, ..., starttime at index 19


def children(pid: int) -> list[tuple[int, str]]:
    """(pid, start time) of the live child processes of ``pid``."""
    out = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            st = _stat(int(entry.name))
            if st and int(st[1]) == pid and st[0] != "Z":
                out.append((int(entry.name), st[19]))
    return out


def alive(proc: tuple[int, str]) -> bool:
    st = _stat(proc[0])
    return st is not None and st[0] != "Z" and st[19] == proc[1]


def wait_for(condition, timeout: float, what: str):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = condition()
        if value:
            return value
        time.sleep(0.05)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


def assert_gone(procs, timeout: float = 5.0) -> None:
    """All of ``procs`` end within ``timeout`` seconds (an orphan would live on)."""
    try:
        wait_for(lambda: not any(alive(p) for p in procs), timeout, "the workers to exit")
    except AssertionError:
        left = [p for p in procs if alive(p)]
        for pid, _ in left:           # do not leave them behind
            os.kill(pid, signal.SIGKILL)
        raise AssertionError(f"orphaned workers {left} still ran {timeout} s after their parent was killed")


def skip_if_the_code_changed(reference: Path) -> None:
    """An edit of the simulation source since the reference run changes every key (and maybe every
    value): not a fault of the sweep, so the comparison would say nothing."""
    if stored(reference / "sweep.jsonl")[0]["point"]["code"] != code_version():
        pytest.skip("the simulation source changed since the reference run")


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> Path:
    """The folder of one uninterrupted run of the smoke sweep."""
    out = tmp_path_factory.mktemp("reference")
    assert run_here(out, "--workers", "2") == 0
    assert len(stored(out / "sweep.jsonl")) == POINTS
    return out


# ------------------------------------------------------------------------------- finding 1: checksums
@pytest.mark.bad_input(
    'a line of `OUT/sweep.jsonl` edited by hand, damaged, not UTF-8 or torn by a kill',
    '`viscogym reproduce`',
    'one warning with the counts; those points are computed again (each line carries a sha256 of its '
    'content), every other line is reused',
    section='commands',
    also=('tests/reliability/test_sweep_faults.py::test_a_line_that_is_not_utf8_is_computed_again_with_a_warning', 'tests/reproduce/test_sweep.py::test_results_file_survives_a_torn_line'))
@pytest.mark.slow
def test_an_edited_result_line_is_computed_again_with_a_warning(reference, tmp_path, capsys):
    skip_if_the_code_changed(reference)
    lines = (reference / "sweep.jsonl").read_text().splitlines()
    original = json.loads(lines[5])
    edited = json.loads(lines[5])
    edited["result"]["omega"][0] = -1.0            # a hand edit; key, point and checksum unchanged
    out = tmp_path / "edited"
    out.mkdir()
    (out / "sweep.jsonl").write_text("\n".join(lines[:5] + [json.dumps(edited)] + lines[6:]) + "\n")
    capsys.readouterr()
    assert run_here(out, "--workers", "1") == 0
    captured = capsys.readouterr()
    assert captured.err.count("\n") == 1 and "1 line(s) whose checksum does not match" in captured.err
    assert "sweep: 1 point(s) computed, 23 read" in captured.out
    assert (out / "summary.csv").read_text() == (reference / "summary.csv").read_text()
    assert stored(out / "sweep.jsonl")[-1]["result"] == original["result"]

    # the edit matters: the same line with a checksum that fits it is reused and changes the summary
    resigned = tmp_path / "resigned"
    resigned.mkdir()
    edited["sum"] = line_checksum(edited)
    (resigned / "sweep.jsonl").write_text("\n".join(lines[:5] + [json.dumps(edited)] + lines[6:]) + "\n")
    assert run_here(resigned) == 0
    assert "sweep: 0 point(s) computed, 24 read" in capsys.readouterr().out
    assert (resigned / "summary.csv").read_text() != (reference / "summary.csv").read_text()


@pytest.mark.bad_input(
    'a line of `OUT/sweep.jsonl` with a recomputed checksum whose result does not fit its point (a string, '
    'null, 1e308, three values for one angle, a key of another task)',
    '`viscogym reproduce`',
    'one warning with the count and the first misfit; those points are computed again (a traceback, an '
    'overflow or a wrong summary before)',
    section='commands')
@pytest.mark.slow
def test_a_crafted_line_that_does_not_fit_its_point_is_computed_again(reference, tmp_path, capsys):
    skip_if_the_code_changed(reference)
    lines = (reference / "sweep.jsonl").read_text().splitlines()
    crafted = []
    for k, change in enumerate((lambda r: r.update(omega=["x"]), lambda r: r.update(omega=None),
                                lambda r: r.update(omega=[1e308]), lambda r: r.update(omega=[0.1, 0.2, 0.3]),
                                lambda r: r.update(state="fixed"))):
        rec = json.loads(lines[k])
        change(rec["result"])
        rec["sum"] = line_checksum(rec)              # a checksum is no signature: it fits the crafted line
        crafted.append(json.dumps(rec))
    out = tmp_path / "crafted"
    out.mkdir()
    (out / "sweep.jsonl").write_text("\n".join(crafted + lines[5:]) + "\n")
    capsys.readouterr()
    assert run_here(out, "--workers", "1") == 0
    captured = capsys.readouterr()
    assert captured.err.count("\n") == 1 and "5 stored result(s) do not fit their point (e.g. omega of" in captured.err
    assert "sweep: 5 point(s) computed, 19 read" in captured.out
    assert (out / "summary.csv").read_text() == (reference / "summary.csv").read_text()


def test_every_task_s_own_results_fit_its_check():
    """The check refuses only what a task cannot return: a real result of each task passes it."""
    from viscogym.reproduce.tasks import result_error

    assert result_error({"task": "angles", "thetas": [0.0, 1.0]},
                        {"theta0": [0.0, 1.0], "omega": [0.01, None], "theta_mid": [0.0, 1.0], "speed": [0.1, 0.1],
                         "amplitude": [0.2, 0.2], "substeps": 0}) is None
    assert result_error({"task": "long", "beats": 5},
                        {"theta": [0.0, 0.1], "beats": 2, "state": "rotating", "substeps": 3}) is None
    assert result_error({"task": "path", "thetas": [0.0], "beats": 20, "every": 10},
                        {"x": [[0.0, 1.0, 2.0]], "y": [[0.0, 0.5, 1.0]], "every": 10}) is None
    assert "theta" in result_error({"task": "long", "beats": 1}, {"theta": [0.0, 0.1], "beats": 2, "state": "fixed",
                                                                   "substeps": 0})


# ------------------------------------------------------------------------------- finding 6: odd files
@pytest.mark.slow
def test_a_line_that_is_not_utf8_is_computed_again_with_a_warning(reference, tmp_path, capsys):
    skip_if_the_code_changed(reference)
    lines = (reference / "sweep.jsonl").read_bytes().splitlines()
    lines[2] = lines[2].replace(b'"omega"', b'"\xff\xfemega"')     # not UTF-8
    (tmp_path / "sweep.jsonl").write_bytes(b"\n".join(lines) + b"\n")
    capsys.readouterr()
    assert run_here(tmp_path, "--workers", "1") == 0
    captured = capsys.readouterr()
    assert captured.err.count("\n") == 1 and "1 unreadable line(s)" in captured.err
    assert "sweep: 1 point(s) computed, 23 read" in captured.out
    assert (tmp_path / "summary.csv").read_text() == (reference / "summary.csv").read_text()


@pytest.mark.bad_input(
    'an `OUT/sweep.jsonl` that is a directory',
    '`viscogym reproduce`',
    'exit 2 naming the path',
    section='commands')
def test_a_results_file_that_is_a_directory_is_one_line(tmp_path, capsys):
    (tmp_path / "sweep.jsonl").mkdir()
    assert run_here(tmp_path) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "sweep.jsonl: is a directory" in err
    assert not (tmp_path / "summary.csv").exists()


@pytest.mark.bad_input(
    "an output file's name (`OUT/omega-alpha.png`, `OUT/summary.csv`) taken by a directory; a file-size "
    "limit (`ulimit -f`) while the figures are written",
    "`viscogym reproduce`",
    "exit 2 naming the file: a directory before the sweep, the size limit when it is met (what "
    "`OUT/sweep.jsonl` holds is reused by the next run)",
    section="commands",
    also=("tests/reliability/test_sweep_faults.py::test_a_file_size_limit_while_writing_the_figures_is_one_line_and_keeps_the_sweep",))
@pytest.mark.parametrize("name", ["smoke.png", "summary.csv"])
def test_an_output_name_taken_by_a_directory_is_refused_before_the_sweep(tmp_path, capsys, name):
    (tmp_path / name).mkdir()
    assert run_here(tmp_path) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"{name}: is a directory" in err
    assert not (tmp_path / "sweep.jsonl").exists()            # refused before any point was computed


@pytest.mark.bad_input(
    "a results file `OUT/sweep.jsonl` or a lock (`OUT/.lock`, a run's `train.lock`) that is a symbolic "
    "link, e.g. to a file of the user's",
    "`viscogym reproduce`, `python -m baselines.train`",
    "one line naming the link, exit 2; the link's target is neither written nor truncated (they used to be)",
    section="files",
    also=("tests/reliability/test_sweep_faults.py::test_a_symlinked_training_lock_is_refused_and_its_target_kept",))
@pytest.mark.parametrize("name", ["sweep.jsonl", ".lock"])
def test_a_symlinked_results_file_or_lock_is_refused_and_its_target_kept(tmp_path, capsys, name):
    victim = tmp_path / "victim.txt"
    victim.write_text("keep me\n")
    out = tmp_path / "out"
    out.mkdir()
    (out / name).symlink_to(victim)
    assert run_here(out) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "symbolic link" in err
    assert victim.read_text() == "keep me\n"


def test_a_symlinked_training_lock_is_refused_and_its_target_kept(tmp_path):
    from baselines import train as T

    victim = tmp_path / "victim.txt"
    victim.write_text("keep me\n")
    run = tmp_path / "run"
    run.mkdir()
    (run / "train.lock").symlink_to(victim)
    with pytest.raises(SystemExit) as err:
        T.train("Viscotaxis-v0", 0, {}, run, progress=False)
    assert "symbolic link" in str(err.value.code) and "\n" not in str(err.value.code)
    assert victim.read_text() == "keep me\n"


def test_a_file_size_limit_while_writing_the_figures_is_one_line_and_keeps_the_sweep(tmp_path):
    """``ulimit -f 4`` (4 KiB): what cannot be written (a line of sweep.jsonl, a figure) is one line
    and exit 2; a run without the limit then completes from what was kept (a torn last line is
    computed again)."""
    import resource
    import subprocess
    import sys

    def limit():
        resource.setrlimit(resource.RLIMIT_FSIZE, (4096, 4096))

    res = subprocess.run([sys.executable, "-m", "viscogym", "reproduce", "smoke", "--out", str(tmp_path),
                          "--no-progress"], capture_output=True, text=True, timeout=600, preexec_fn=limit)
    assert res.returncode == 2, res.stderr
    assert res.stderr.count("\n") == 1 and "File too large" in res.stderr
    again = subprocess.run([sys.executable, "-m", "viscogym", "reproduce", "smoke", "--out", str(tmp_path),
                            "--no-progress"], capture_output=True, text=True, timeout=600)
    assert again.returncode == 0, again.stderr
    assert (tmp_path / "smoke.png").exists() and (tmp_path / "summary.csv").exists()


@pytest.mark.bad_input(
    'an `--out` that is a file, lies under a file or cannot be made',
    '`viscogym passive`, `viscogym reproduce`',
    'exit 2 naming the path, before any work; nothing written',
    section='commands',
    also=('tests/cli/test_cli.py::test_passive_out_that_is_a_file_is_refused_before_the_run',))
@pytest.mark.parametrize("where", ["out", "parent"])
def test_an_out_that_is_a_file_is_one_line(tmp_path, capsys, where):
    path = tmp_path / "a-file"
    path.write_text("not a folder\n")
    out = path if where == "out" else path / "sub"
    assert run_here(out) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"--out {out}:" in err
    assert path.read_text() == "not a folder\n"


# ------------------------------------------------------------------------------- finding 5: --workers
@pytest.mark.bad_input(
    '`--workers 0`, `--workers -3`',
    '`viscogym reproduce`',
    'exit 2: an integer >= 1, or no `--workers` for all CPUs',
    section='commands')
@pytest.mark.parametrize("workers", ["0", "-3"])
def test_workers_below_one_are_refused(tmp_path, capsys, workers):
    out = tmp_path / "out"
    assert run_here(out, "--workers", workers) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"--workers {workers}: expected an integer >= 1" in err
    assert not out.exists()                      # refused before anything was made


@pytest.mark.bad_input(
    '`--workers 1000` on the local pool, `--address` without `--backend ray`',
    '`viscogym reproduce`',
    'exit 2 naming the allowed range (the CPUs here) or the backend the option needs, before any work',
    section='commands')
def test_more_workers_than_cpus_and_an_address_without_ray_are_refused(tmp_path, capsys):
    from viscogym.reproduce.sweep import default_workers

    out = tmp_path / "out"
    assert run_here(out, "--workers", "1000") == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"--workers 1000: allowed 1 to {default_workers()} (the CPUs here" in err
    assert run_here(out, "--address", "auto") == 2
    assert "--address auto: only with --backend ray" in capsys.readouterr().err
    assert not out.exists()


# ------------------------------------------------------------------------------- found on the way: cold cache
def test_a_worker_set_to_one_thread_may_still_compile():
    """A pool worker imports numba (all CPUs) before its set-up asks for one thread; with a cold
    cache it then compiles every kernel. numba rereads NUMBA_NUM_THREADS at each compilation and
    raised once the set-up had changed it. Here: the same set-up in this process, then a compilation."""
    import numba
    if numba.config.NUMBA_NUM_THREADS == 1:
        pytest.skip("needs numba's pool of more than one thread")
    threads, saved = numba.get_num_threads(), {k: os.environ.get(k) for k in SINGLE_THREAD_ENV}
    try:
        _single_thread()
        assert numba.get_num_threads() == 1
        assert numba.njit(lambda x: x + 1)(1) == 2
    finally:
        for k, v in saved.items():
            os.environ.pop(k, None) if v is None else os.environ.__setitem__(k, v)
        numba.set_num_threads(threads)


# ------------------------------------------------------------------------------- findings 2 and 3
@pytest.mark.bad_input(
    'a second `reproduce` on an `--out` a running one uses',
    'CLI',
    'exit 2 at once naming the running process (lock `OUT/.lock`, freed by the kernel when its owner '
    'dies, even by SIGKILL)',
    section='commands')
@pytest.mark.slow
def test_a_second_run_on_the_folder_is_refused_and_the_killed_first_leaves_no_workers(tmp_path):
    """Two processes on one --out: the second fails at once naming the first; SIGKILL of the first
    (mid-sweep, two workers busy) ends its workers within seconds."""
    path = tmp_path / "sweep.jsonl"
    first = subprocess.Popen(command(tmp_path, "--workers", "2"), env=ENV, stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL)
    try:
        wait_for(lambda: count_lines(path) >= 1 or first.poll() is not None, 90, "a first result")
        first.send_signal(signal.SIGSTOP)           # it keeps the lock however slowly the second starts
        workers = children(first.pid)
        assert len(workers) >= 2                     # two workers (and multiprocessing's resource tracker)
        assert json.loads((tmp_path / ".lock").read_text())["pid"] == first.pid
        t0 = time.monotonic()
        second = subprocess.run(command(tmp_path, "--workers", "2"), env=ENV, capture_output=True, text=True,
                                timeout=60)
        elapsed = time.monotonic() - t0
        assert second.returncode == 2, second.stderr
        assert second.stderr.count("\n") == 1 and f"process {first.pid} is running viscogym reproduce" in second.stderr
        assert elapsed < 15.0                        # python start-up, not a sweep
        assert count_lines(path) < POINTS            # (no second sweep wrote every key again)
    finally:
        first.kill()
        first.wait(timeout=30)
    assert_gone(workers, timeout=5.0)
    keys = [r["key"] for r in stored(path)]
    assert len(keys) == len(set(keys))


# ------------------------------------------------------------------------------- finding 4: Ray address
@pytest.mark.bad_input(
    'an `--address` where nothing, or nothing Ray-like, answers',
    '`reproduce --backend ray`',
    'exit 2 within about 5 to 10 s naming the address and the accepted forms',
    section='commands',
    also=('tests/reliability/test_sweep_faults.py::test_an_address_where_something_silent_listens_fails_within_seconds',))
def test_an_unreachable_ray_address_fails_within_seconds(tmp_path):
    t0 = time.monotonic()
    res = subprocess.run(command(tmp_path, "--backend", "ray", "--address", "127.0.0.1:1"), env=ENV,
                         capture_output=True, text=True, timeout=60)
    elapsed = time.monotonic() - t0
    assert res.returncode == 2, res.stderr
    assert res.stderr.count("\n") == 1 and "Ray address 127.0.0.1:1: no answer" in res.stderr
    assert elapsed < 15.0                            # python start-up and one refused connection


@pytest.mark.slow
def test_an_address_where_something_silent_listens_fails_within_seconds(tmp_path):
    """The port takes the connection but never answers (ray.init waited about 40 s per try there)."""
    with socket.create_server(("127.0.0.1", 0)) as server:
        address = f"127.0.0.1:{server.getsockname()[1]}"
        t0 = time.monotonic()
        res = subprocess.run(command(tmp_path, "--backend", "ray", "--address", address), env=ENV,
                             capture_output=True, text=True, timeout=60)
        elapsed = time.monotonic() - t0
    assert res.returncode == 2, res.stderr
    assert res.stderr.count("\n") == 1 and f"Ray address {address}: no answer (timed out)" in res.stderr
    assert elapsed < 15.0                            # python start-up and the 5 s probe


# ------------------------------------------------------------------------------- finding 7: fault injection
@pytest.mark.bad_input(
    'Ctrl-C, SIGTERM or SIGKILL during a sweep',
    'CLI',
    'Ctrl-C: workers stopped, exit 130; SIGTERM the same, exit 143 (it used to leave leaked semaphores and '
    'the lock); SIGKILL: the workers exit with their parent; a rerun resumes and stores each point once',
    section='commands',
    also=('tests/reliability/test_sweep_faults.py::test_a_second_run_on_the_folder_is_refused_and_the_killed_first_leaves_no_workers',))
@pytest.mark.slow
def test_random_kills_and_resumes_lose_duplicate_and_change_nothing(reference, tmp_path):
    """Kill a run at random points (SIGINT, SIGTERM or SIGKILL once a random number of results is stored,
    after a random delay; one SIGKILL during start-up), resume, repeat; then compare with the
    uninterrupted run."""
    skip_if_the_code_changed(reference)
    rng = random.Random(7)
    path = tmp_path / "sweep.jsonl"
    plan = [signal.SIGINT, signal.SIGTERM, signal.SIGKILL]
    rng.shuffle(plan)
    caught_mid_sweep = set()
    for attempt, sig in enumerate([signal.SIGKILL] + plan + [None]):
        before = count_lines(path)
        run = subprocess.Popen(command(tmp_path, "--workers", "2"), env=ENV, stdout=subprocess.DEVNULL,
                               stderr=subprocess.PIPE, text=True)
        if sig is None:                              # the last run finishes
            _, err = run.communicate(timeout=120)
            assert run.returncode == 0, err
            break
        if attempt == 0:                             # killed while starting (importing, spawning workers):
            deadline = time.monotonic() + rng.uniform(0.5, 4.0)   # a random moment, but before its first
            while time.monotonic() < deadline and count_lines(path) == 0 and run.poll() is None:   # result:
                time.sleep(0.01)                     # on a quiet machine the whole sweep ends within 4 s
        else:
            target = before + rng.randint(1, max(1, (POINTS - before) // 3))
            wait_for(lambda: count_lines(path) >= target or run.poll() is not None, 90, f"{target} results")
            time.sleep(rng.uniform(0.0, 0.3))
        workers = children(run.pid)
        if run.poll() is not None:                   # finished before the kill
            assert run.wait() == 0
            break
        run.send_signal(sig)
        t0 = time.monotonic()
        run.wait(timeout=30)
        stop_s = time.monotonic() - t0
        assert_gone(workers, timeout=10.0 if attempt == 0 else 5.0)  # one still importing exits once it can
        err = run.stderr.read()                      # EOF only once no worker holds the pipe
        run.stderr.close()
        if sig in (signal.SIGINT, signal.SIGTERM):        # SIGTERM cleans up as Ctrl-C does
            lines = err.splitlines()
            assert run.returncode == (130 if sig == signal.SIGINT else 143), err
            assert lines[-1] == f"viscogym reproduce: {'interrupted' if sig == signal.SIGINT else 'terminated'}", err
            assert all(line.startswith("viscogym reproduce: ") for line in lines), err   # no traceback
            assert stop_s < 2.0
        else:
            assert run.returncode == -signal.SIGKILL
        if 0 < count_lines(path) < POINTS:
            caught_mid_sweep.add(sig)
    assert caught_mid_sweep == {signal.SIGINT, signal.SIGTERM, signal.SIGKILL}
    skip_if_the_code_changed(reference)

    expected = {r["key"]: r["result"] for r in stored(reference / "sweep.jsonl")}
    got = stored(path)
    keys = [r["key"] for r in got]
    assert len(keys) == len(set(keys)) == POINTS     # nothing lost, nothing twice
    assert {r["key"]: r["result"] for r in got} == expected   # nothing changed (plain JSON: exact)
    assert (tmp_path / "summary.csv").read_text() == (reference / "summary.csv").read_text()
