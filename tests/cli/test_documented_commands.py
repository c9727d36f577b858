"""Every command the README and docs/ show runs as written.

The commands are read from the documents themselves: fenced shell blocks and inline code that start
with ``viscogym`` or ``python -m``, without placeholders (SCENE, ID, ``[...]``, ``|``). Each must have
an entry in :data:`RUNS` (run in a scratch folder, with the documented flags that shrink a long run
appended, and its exit status checked) or in :data:`ELSEWHERE` (a run too long for the suite, with
the test that runs it in a small setting, or an address that only exists on a cluster). A command
added to the docs without an entry fails :func:`test_every_documented_command_has_an_entry`.
"""
from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DOCUMENTS = [ROOT / "README.md", ROOT / "baselines" / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
PLACEHOLDER = re.compile(r"\b(SCENE|ID|ZIP|DIR|FILE|NAME|ADDR|CSV|PNG|K|N|A|HEAD)\b|\[|\||\.\.\.|<")

RUNS: dict[str, tuple[list[str], tuple[int, ...]]] = {
    # command as documented -> (flags appended to shrink it, allowed exit statuses)
    "viscogym scenes": ([], (0,)),
    "viscogym measure viscotaxis-paper": (["--set", "run.beats=3", "--set", "run.transient=1", "--set",
                                           "flagellum.beads=10"], (0,)),
    "viscogym measure viscotaxis-paper --set integrator.tolerance=0.01": (
        ["--set", "run.beats=3", "--set", "run.transient=1", "--set", "flagellum.beads=10", "--json"], (0,)),
    "viscogym bench --quick": ([], (0,)),
    "viscogym bench env": (["--quick", "--episodes", "16", "--beats", "2", "--beads", "10"], (0,)),
    "viscogym bench spp": (["--quick"], (0,)),
    "viscogym bench actions": (["--quick"], (0,)),
    "viscogym bench peer": (["--quick"], (0,)),
    "viscogym bench ppo": (["--quick"], (0,)),
    "viscogym bench spp --accuracy": (["--quick"], (0, 1)),      # 1: a swimmer beyond 2 % (reported)
    "viscogym bench tolerance --plot docs/images/tolerance.png": (["--quick"], (0,)),
    "viscogym passive": (["--angles", "2", "--alphas", "0.4", "--beats", "4", "--beads", "10"], (0, 1)),
    "viscogym calibrate viscotaxis --out viscogym/simulation/rates/viscotaxis.json": (
        ["--c0", "2", "--sigma", "2", "--steps", "32", "--set", "flagellum.beads=8"], (0,)),
    "viscogym calibrate paper-symmetric --out viscogym/simulation/rates/paper.json": (
        ["--c0", "2", "--sigma", "2", "--steps", "32", "--set", "flagellum.beads=8"], (0,)),
    "python -m tests.mutation --list": ([], (0,)),
    "python -m baselines.compare --shipped": (["--env", "Viscotaxis-v0", "--episodes", "2", "--beats", "3",
                                              "--no-progress"], (0,)),
    "python -m baselines.compare --shipped --out baselines/results": (
        ["--env", "Viscotaxis-v0", "--episodes", "2", "--beats", "3", "--no-progress"], (0,)),
    "python -m baselines.statistics": ([], (0,)),
}
"""Commands run here, in a scratch folder (their outputs land there)."""

NAME_ONLY = "a command's name in the text, not a command line (its usage: the README's table of commands)"
ELSEWHERE: dict[str, str] = {
    "python -m baselines.compare --budget": "trains PPO for minutes: the README's main job, run by hand",
    "python -m baselines.cards --videos": "writes every card and video: tests/baselines/test_cards.py",
    "python -m baselines.train --env Viscotaxis-v0 --timesteps 40960 --fresh": "minutes of training: tests/baselines/test_baselines.py",
    "python -m baselines.train --env Viscotaxis-v0 --seed 0 1 2 --ship baselines/trained --fresh":
        "three seeds of training, minutes, and rewrites the shipped agents: tests/baselines/test_baselines.py",
    "python -m baselines.train --env ViscotaxisRandomGradient-v0 --seed 0 1 2 --ship baselines/trained --fresh":
        "three seeds of training, minutes, and rewrites the shipped agents: tests/baselines/test_baselines.py",
    "python -m baselines.train --algo ppo_lstm --env ViscotaxisEgocentric-v0":
        "RecurrentPPO training, minutes: tests/baselines/test_recurrent.py (a short run, resumed)",
    "python -m baselines.compare --runs runs": "needs a folder of training runs: tests/baselines/test_baselines.py::test_compare_runs_reads_training_run_folders",
    "python -m baselines.rllib --env Viscotaxis-v0 --iterations 25": "minutes on Ray: tests/baselines/test_rllib.py (two iterations)",
    "python -m rl_zoo3.train --algo ppo --env Viscotaxis-v0 --gym-packages viscogym --conf-file baselines/zoo/ppo.yml":
        "RL Zoo training: tests/baselines/test_zoo.py (a short run and its replay)",
    "python -m rl_zoo3.enjoy --algo ppo --env Viscotaxis-v0 --gym-packages viscogym -f logs/ --no-render -n 2000":
        "needs the zoo's logs: tests/baselines/test_zoo.py",
    "python -m tests.mutation": "every planted mistake, half an hour: tests/regression/test_mutation_catalogue.py",
    "python -m tests.mutation --only bending-force-1.01 reward-sign": "reruns the suite twice: tests/regression/test_mutation_catalogue.py",
    "python -m pytest -q -m \"not slow\"": "the suite itself",
    "python -m pytest -q tests/physics": "the suite itself",
    "python -m tests.regression.pins --write": "rewrites the pins: only for a change meant to alter results",
    "python -m tests.bad_input_page --write": "rewrites docs/bad-input.md: test_the_bad_input_page_is_generated_from_the_tests_it_names holds it",
    "python -m baselines.noise_sweep": "trains PPO at several noise levels: tests/baselines/test_noise_sweep.py",
    "viscogym reproduce": "every figure of the paper, minutes: tests/reproduce/test_sweep.py",
    "python -m baselines.constant": "the sweep of every task, 3 min: tests/baselines/test_constant.py (a point recomputed)",
    "python -m baselines.tune --env ViscotaxisLandscape-v0 --trials 20 --timesteps 200000":
        "twenty trainings, hours: tests/baselines/test_tune.py runs a search of two tiny trials",
    "viscogym reproduce penetration": "15 s: tests/analysis/test_penetration.py::test_reproduce_penetration_writes_its_figure_and_its_checks_hold",
    "viscogym bench": "the full benchmark, minutes: `viscogym bench --quick` runs here",
    "viscogym bench physics --quick": "the same run as `viscogym bench --quick` (physics is the default target), which runs here",
    "python -m baselines.replay": NAME_ONLY,
    "python -m baselines.cards": NAME_ONLY,
    "python -m baselines.compare": NAME_ONLY,
    "python -m baselines.train --env ViscotaxisLandscape-v0 --seed 0 1 2 --ship baselines/trained --fresh":
        "three seeds of training, minutes, and rewrites the shipped agents: tests/baselines/test_baselines.py",
    "python -m baselines.train": NAME_ONLY,
    "python -m baselines.score": NAME_ONLY,
    "python -m baselines.tune": NAME_ONLY,
    "viscogym calibrate": NAME_ONLY,
    "viscogym measure": NAME_ONLY,
}
"""Commands not run here, with the reason and where they are exercised."""


def documented_commands() -> dict[str, str]:
    """Concrete commands of the documents -> the document that shows them first."""
    found: dict[str, str] = {}
    for doc in DOCUMENTS:
        text = doc.read_text(encoding="utf-8")
        lines = []
        for block in re.findall(r"```(?:bash|sh|console)?\n(.*?)```", text, re.S):
            lines += [line.split("  #")[0].strip() for line in block.splitlines()]
        lines += [" ".join(m.split()) for m in re.findall(r"`((?:viscogym|python -m) [^`]+)`", text)]
        for line in lines:
            if line.startswith(("viscogym ", "python -m ")) and not PLACEHOLDER.search(line):
                found.setdefault(line, doc.name)
    return found


def test_every_documented_command_has_an_entry():
    missing = {c: d for c, d in documented_commands().items() if c not in RUNS and c not in ELSEWHERE}
    assert not missing, f"documented commands without an entry in RUNS or ELSEWHERE: {missing}"
    stale = [c for c in (*RUNS, *ELSEWHERE) if c not in documented_commands()]
    assert not stale, f"entries for commands the documents no longer show: {stale}"


def _argv(command: str) -> list[str]:
    words = shlex.split(command)
    if words[0] == "viscogym":
        return [sys.executable, "-m", "viscogym", *words[1:]]
    return [sys.executable, *words[1:]] if words[0] == "python" else words


@pytest.mark.slow
@pytest.mark.parametrize("command", sorted(RUNS))
def test_documented_command_runs(command, tmp_path):
    shrink, allowed = RUNS[command]
    for out in re.findall(r"--(?:out|plot) (\S+)", command):
        (tmp_path / out).parent.mkdir(parents=True, exist_ok=True)
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    res = subprocess.run(_argv(command) + shrink, cwd=tmp_path, env=env, capture_output=True, text=True,
                         timeout=600, stdin=subprocess.DEVNULL)
    assert res.returncode in allowed, f"{command} {' '.join(shrink)}: exit {res.returncode}\n{res.stdout[-2000:]}\n{res.stderr[-2000:]}"


def test_the_bad_input_page_is_generated_from_the_tests_it_names():
    """docs/bad-input.md is exactly what tests/bad_input_page.py makes from the tests' bad_input
    markers (a row stands only on a test), and every further test a row names exists."""
    from tests.bad_input_page import PAGE, collect_rows, page

    rows = collect_rows()
    assert len(rows) >= 50
    assert PAGE.read_text() == page(rows), "docs/bad-input.md is stale: python -m tests.bad_input_page --write"
    for row in rows:
        for ref in row.tests:
            path, _, test = ref.partition("::")
            assert f"def {test}(" in (ROOT / path).read_text(), ref