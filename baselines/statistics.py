"""Statistics over tasks and training seeds, after Agarwal et al. (NeurIPS 2021, "Deep reinforcement
learning at the edge of the statistical precipice"), computed with their library ``rliable``.

    python -m baselines.statistics [--table baselines/results/comparison.csv] [--out DIR]

The unit is a *run*: one training seed of one algorithm on one task, scored by its mean return over
the comparison's seeded episodes. Its **normalised score** is (R - R_passive) / (R_ceiling - R_passive)
with the passive swimmer's return and the task's ceiling from the same table (0: no better than not
steering; 1: the physics bound; :func:`baselines.score.normalised`). Per algorithm the scores form a
(seeds x tasks) matrix. The hand-made rules enter as one more "algorithm", ``best rule``: on each task
the best return of the rules that see only the task's observation (no oracle), one run per task.

``aggregate.csv`` (written beside the table by ``python -m baselines.compare``, checked by
``compare --shipped``) has one row per estimate, ``kind, algorithm, versus, task, tau, value, lo, hi``:

- ``score``: the mean normalised score over an algorithm's seeds on one ``task`` (no interval);
- ``iqm``, ``mean``, ``median``, ``optimality_gap``: over every run of the algorithms that have runs on
  every task, with 95 % stratified-bootstrap intervals (runs resampled within each task,
  :data:`REPS` replications, percentile method, seeded: :data:`BOOTSTRAP_SEED`);
- ``profile``: the performance profile, the fraction of runs whose score exceeds ``tau``, with its interval;
- ``improvement``: the probability that a run of ``algorithm`` beats a run of ``versus`` on a task
  (Mann-Whitney, averaged over the tasks), with its interval.

An algorithm without runs on every task (e.g. RecurrentPPO on the egocentric task alone) gets
``score`` rows only. ``aggregate.png`` draws the intervals, the profiles and the probabilities.
"""
from __future__ import annotations

import csv
import sys
from pathlib import Path

import numpy as np

from viscogym.utils import files
from viscogym.utils.shell import OneLineParser

REPS = 10_000
"""Bootstrap replications of each interval."""
BOOTSTRAP_SEED = 20211206
"""Seed of the bootstrap's RandomState (the intervals are the same on every run and machine)."""
TAUS = tuple(round(0.05 * k, 2) for k in range(0, 22))
"""Thresholds of the performance profile (normalised score 0 to 1.05)."""
AGGREGATES = ("iqm", "mean", "median", "optimality_gap")
FIELDS = ("kind", "algorithm", "versus", "task", "tau", "value", "lo", "hi")
RULE = "best rule"
RULES = ("heuristic", "sensing", "klinotaxis", "landscape")
"""The hand-made rules that see only the task's observation (the oracle reads the true gradient)."""
ABS_TOLERANCE = 2e-3
"""Largest difference of a normalised quantity that ``compare --shipped`` accepts across machines:
the table's rows may move by rounding and its branching episodes (the landscape climber's return
by 7.6e-4 of 1.9 on another machine), a regression moves a score by far more."""


def _rows(table: Path) -> list[dict]:
    with open(table, newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def normalised(value, rows: list[dict]) -> float:
    """(value - passive) / (ceiling - passive), the passive return and the ceiling from the comparison
    rows of one task (``rows``: dicts of the table, as read or as compare makes them)."""
    passive = next(float(r["return_mean"]) for r in rows if r["policy"] == "passive")
    ceiling = float(rows[0]["ceiling"])
    return (float(value) - passive) / (ceiling - passive)


def score_matrices(rows: list[dict]) -> tuple[list[str], dict[str, np.ndarray], dict[str, dict[str, np.ndarray]]]:
    """(tasks, {algorithm: (runs x tasks) scores} of the algorithms with runs on every task,
    {algorithm: {task: scores of its runs}} of all) from the comparison table's rows."""
    from .train import ALGOS

    tasks = list(dict.fromkeys(r["env_id"] for r in rows))
    per_task: dict[str, dict[str, list[float]]] = {}
    for task in tasks:
        mine = [r for r in rows if r["env_id"] == task]

        def norm(value: float) -> float:
            return normalised(value, mine)

        rules = [float(r["return_mean"]) for r in mine if r["policy"] in RULES]
        if rules:
            per_task.setdefault(RULE, {})[task] = [norm(max(rules))]
        for algo in ALGOS:
            runs = [norm(float(r["return_mean"])) for r in mine if r["policy"].startswith(f"{algo} seed")]
            if runs:
                per_task.setdefault(algo, {})[task] = runs
    scores = {algo: {t: np.array(v) for t, v in by_task.items()} for algo, by_task in per_task.items()}
    complete = {}
    for algo, by_task in scores.items():
        if set(by_task) == set(tasks) and len({len(v) for v in by_task.values()}) == 1:
            complete[algo] = np.stack([by_task[t] for t in tasks], axis=1)
    return tasks, complete, scores


def _aggregate_fn():
    from rliable import metrics

    fns = {"iqm": metrics.aggregate_iqm, "mean": metrics.aggregate_mean, "median": metrics.aggregate_median,
           "optimality_gap": metrics.aggregate_optimality_gap}
    return lambda x: np.array([fns[k](x) for k in AGGREGATES])


def probability_of_improvement(x: np.ndarray, y: np.ndarray) -> float:
    """P(X > Y) of rliable's ``metrics.probability_of_improvement`` (the Mann-Whitney U statistic
    over nx ny per task, ties counting one half, averaged over the tasks; x, y: runs x tasks),
    counted directly: scipy's test per task made the bootstrap 400x slower (8.7 ms a call)."""
    greater = (x[:, None, :] > y[None, :, :]).sum(axis=(0, 1))
    ties = (x[:, None, :] == y[None, :, :]).sum(axis=(0, 1))
    return float(np.mean((greater + 0.5 * ties) / (x.shape[0] * y.shape[0])))


def _bootstrap(rly, data: dict, fn, reps: int) -> tuple[dict, dict]:
    """rliable's stratified bootstrap of ``fn`` over ``data``, seeded with :data:`BOOTSTRAP_SEED`.
    rliable 1.2 draws its resampling indices from numpy's global generator (np.random.choice), not
    from the ``random_state`` it passes on, so the global state is seeded here and restored after."""
    import warnings

    saved = np.random.get_state()
    np.random.seed(BOOTSTRAP_SEED)
    try:
        with warnings.catch_warnings():    # arch would rather have a Generator; rliable passes a RandomState
            warnings.filterwarnings("ignore", "random_state is deprecated", FutureWarning)
            return rly.get_interval_estimates(data, fn, reps=reps,
                                              random_state=np.random.RandomState(BOOTSTRAP_SEED))
    finally:
        np.random.set_state(saved)


def estimates(rows: list[dict], reps: int = REPS) -> list[dict]:
    """The rows of ``aggregate.csv`` (module docstring) of the comparison table's rows."""
    from rliable import library as rly

    tasks, complete, scores = score_matrices(rows)
    out = []
    for algo, by_task in scores.items():
        for task, runs in by_task.items():
            out.append({"kind": "score", "algorithm": algo, "task": task, "value": float(runs.mean())})
    if not complete:
        return out

    point, ci = _bootstrap(rly, complete, _aggregate_fn(), reps)
    for algo in complete:
        for k, name in enumerate(AGGREGATES):
            out.append({"kind": name, "algorithm": algo, "value": float(point[algo][k]),
                        "lo": float(ci[algo][0, k]), "hi": float(ci[algo][1, k])})
    taus = np.array(TAUS)
    point, ci = _bootstrap(rly, complete, lambda x: np.mean(x[..., None] > taus, axis=(0, 1)), reps)
    for algo in complete:
        for k, tau in enumerate(TAUS):
            out.append({"kind": "profile", "algorithm": algo, "tau": tau, "value": float(point[algo][k]),
                        "lo": float(ci[algo][0, k]), "hi": float(ci[algo][1, k])})
    names = [a for a in complete if a != RULE] + ([RULE] if RULE in complete else [])
    pairs = {f"{x},{y}": (complete[x], complete[y]) for i, x in enumerate(names) for y in names[i + 1:]}
    if pairs:
        point, ci = _bootstrap(rly, pairs, probability_of_improvement, reps)
        for key in pairs:
            x, y = key.split(",")
            out.append({"kind": "improvement", "algorithm": x, "versus": y, "value": float(point[key]),
                        "lo": float(ci[key][0, 0] if np.ndim(ci[key]) == 2 else ci[key][0]),
                        "hi": float(ci[key][1, 0] if np.ndim(ci[key]) == 2 else ci[key][1])})
    return out


def write_csv(path: Path, rows: list[dict], fields) -> None:
    """``rows`` as a CSV with the columns ``fields`` (floats as repr: exact), written atomically
    (the tables of ``baselines.compare`` too)."""
    import io

    buf = io.StringIO(newline="")
    w = csv.DictWriter(buf, fieldnames=fields)
    w.writeheader()
    for r in rows:
        w.writerow({k: (repr(float(v)) if isinstance(v, (float, np.floating)) else v) for k, v in r.items()})
    files.write_atomic(path, buf.getvalue(), "table")


def write(rows: list[dict], path: Path) -> None:
    write_csv(path, rows, FIELDS)


def read(path: Path) -> list[dict]:
    with open(path, newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def _key(r: dict) -> tuple:
    return tuple(r.get(k) or "" for k in ("kind", "algorithm", "versus", "task", "tau"))


def check(reference: Path, rows: list[dict]) -> tuple[bool, list[str]]:
    """(ok, every difference) of the estimates ``rows`` against the file ``reference``: the same
    rows, every value, lo and hi within :data:`ABS_TOLERANCE`."""
    ref = {_key(r): r for r in read(reference)}
    new = {_key({k: ("" if v is None else (repr(v) if k == "tau" and isinstance(v, float) else str(v)))
                 for k, v in r.items()}): r for r in rows}
    lines = []
    for key in ref.keys() - new.keys():
        lines.append(f"missing row {key}")
    for key in new.keys() - ref.keys():
        lines.append(f"extra row {key}")
    for key in sorted(ref.keys() & new.keys()):
        for field in ("value", "lo", "hi"):
            a, b = ref[key].get(field) or "", new[key].get(field)
            if a == "" and b is None:
                continue
            if a == "" or b is None or abs(float(a) - float(b)) > ABS_TOLERANCE:
                lines.append(f"{' '.join(k for k in key if k)} {field}: {b!r} against {a!r}")
    return not lines, lines


def table(rows: list[dict]) -> str:
    """The aggregate estimates and probabilities of improvement as a printed table."""
    from viscogym.utils.tables import format_table

    agg = [r for r in rows if r["kind"] in AGGREGATES]
    out = []
    if agg:
        algos = list(dict.fromkeys(r["algorithm"] for r in agg))
        cells = []
        for a in algos:
            cell = {"algorithm": a}
            for r in agg:
                if r["algorithm"] == a:
                    cell[r["kind"]] = f"{r['value']:.3f} [{r['lo']:.3f}, {r['hi']:.3f}]"
            cells.append(cell)
        out.append(format_table(cells, [("algorithm", "algorithm", None)] + [(k, k, None) for k in AGGREGATES],
                                "normalised score over tasks and seeds (0 passive, 1 ceiling), 95 % stratified "
                                "bootstrap intervals"))
    imp = [r for r in rows if r["kind"] == "improvement"]
    if imp:
        out.append(format_table([{"pair": f"P({r['algorithm']} > {r['versus']})",
                                  "p": f"{r['value']:.3f} [{r['lo']:.3f}, {r['hi']:.3f}]"} for r in imp],
                                [("pair", "probability of improvement", None), ("p", "value [95 %]", None)]))
    return "\n\n".join(out)


def plot(rows: list[dict], path: Path) -> None:
    """``path`` (PNG): the aggregate intervals, the performance profiles and the probabilities of improvement."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    agg = [r for r in rows if r["kind"] in AGGREGATES]
    algos = list(dict.fromkeys(r["algorithm"] for r in agg))
    if not algos:
        return
    fig = plt.figure(figsize=(14, 7))
    grid = fig.add_gridspec(2, len(AGGREGATES))
    for j, kind in enumerate(AGGREGATES):
        ax = fig.add_subplot(grid[0, j])
        for i, a in enumerate(algos):
            r = next(r for r in agg if r["algorithm"] == a and r["kind"] == kind)
            ax.plot([r["lo"], r["hi"]], [i, i], lw=8, alpha=0.5, color=f"C{i}", solid_capstyle="butt")
            ax.plot([r["value"]], [i], "k|", ms=16)
        ax.set_yticks(range(len(algos)), algos if j == 0 else [])
        ax.set_ylim(-0.6, len(algos) - 0.4)
        ax.set_title(kind.replace("_", " "))
        ax.set_xlabel("normalised score")
    ax = fig.add_subplot(grid[1, :2])
    for i, a in enumerate(algos):
        prof = [r for r in rows if r["kind"] == "profile" and r["algorithm"] == a]
        tau = [r["tau"] for r in prof]
        ax.plot(tau, [r["value"] for r in prof], color=f"C{i}", label=a)
        ax.fill_between(tau, [r["lo"] for r in prof], [r["hi"] for r in prof], color=f"C{i}", alpha=0.2)
    ax.set_xlabel("normalised score tau (0 passive, 1 ceiling)")
    ax.set_ylabel("fraction of runs with score > tau")
    ax.legend(fontsize=8)
    ax.set_title("performance profiles")
    ax = fig.add_subplot(grid[1, 2:])
    imp = [r for r in rows if r["kind"] == "improvement"]
    for i, r in enumerate(imp):
        ax.plot([r["lo"], r["hi"]], [i, i], lw=8, alpha=0.5, color="C0", solid_capstyle="butt")
        ax.plot([r["value"]], [i], "k|", ms=16)
    ax.axvline(0.5, color="0.6", lw=0.8)
    ax.set_yticks(range(len(imp)), [f"P({r['algorithm']} > {r['versus']})" for r in imp])
    ax.set_ylim(-0.6, max(len(imp), 1) - 0.4)
    ax.set_xlim(0, 1)
    ax.set_title("probability of improvement (per task, averaged), 95 % intervals")
    fig.tight_layout()
    files.save_figure(fig, path, dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    ap = OneLineParser(prog="python -m baselines.statistics", description=__doc__.split("\n\n")[0])
    ap.add_argument("--table", default=str(Path(__file__).parent / "results" / "comparison.csv"),
                    help="a comparison.csv")
    ap.add_argument("--out", help="write aggregate.csv and aggregate.png into this folder")
    args = ap.parse_args(argv)
    if args.out:
        Path(args.out).mkdir(parents=True, exist_ok=True)
    rows = estimates(_rows(Path(args.table)))
    print(table(rows))
    if args.out:
        out = Path(args.out)
        write(rows, out / "aggregate.csv")
        plot(rows, out / "aggregate.png")
        print(f"wrote {out}/aggregate.csv and aggregate.png")
    return 0


if __name__ == "__main__":
    from .cli import exit_with, run_command

    exit_with(run_command("python -m baselines.statistics", main))
