"""Planted mistakes: does the test suite catch each of them?

    python -m tests.mutation [--only NAME ...] [--full] [--list] [--keep DIR]

Each mutation below is one small, plausible mistake (a textual substitution in one source file).
They are applied one at a time to a temporary copy of the repository, the tests of the mutated
area are run there (``--full``: the whole suite), and a table says which tests failed, i.e.
caught the mistake. The exit status is 0 only when every mutation is caught.

The refactoring pins (``tests/regression``) are left out of every run: they would catch any change
of behaviour, and the point is that the tests written against independent references do.

Compiled kernels: every kernel lives in ``viscogym/physics/``, and the test suite compiles into a
numba cache folder keyed by the fingerprint of that source (tests/conftest.py), so a mutated kernel
is always compiled afresh, while mutations outside the kernels reuse the unmutated copy's cache.
Run it after changing a kernel or a test (docs/testing.md); CI does not run it every time.
"""
from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PHYSICS_TESTS = ("tests/physics", "tests/simulation", "tests/analysis")
ENV_TESTS = ("tests/envs",)


@dataclass(frozen=True)
class Mutation:
    name: str
    path: str           # file, relative to the repository root
    old: str            # text replaced (its first occurrence)
    new: str
    tests: tuple = PHYSICS_TESTS
    why: str = ""


MUTATIONS = (
    Mutation("tolerance-margin-1.5x", "viscogym/analysis/tolerance.py",
             "target = MARGIN * tolerance", "target = 1.5 * MARGIN * tolerance",
             why="the tolerance controller accepts step counts whose estimated error is 1.5x the margin"),
    # ---- the ten mistakes of the tests issue ----------------------------------------------------
    Mutation("gradient-mirrored-in-drag", "viscogym/physics/fields.py",
             "eta[i] = _gradient_viscosity(kind, fp, dx, dy, pos[i, 0], pos[i, 1], xc, yc)",
             "eta[i] = _gradient_viscosity(kind, fp, dx, dy, 2.0 * xc - pos[i, 0], 2.0 * yc - pos[i, 1], xc, yc)",
             why="the friction sees the field mirrored through the centre of mass"),
    Mutation("bending-force-1.01", "viscogym/physics/forces.py",
             "    kb3 = chain.kb3\n    u = 0.0", "    kb3 = 1.01 * chain.kb3\n    u = 0.0",
             why="the bending force 1 % too strong (the Newton matrix unchanged)"),
    Mutation("reward-sign", "viscogym/envs/engine.py",
             'reward = np.where(ok, s["log_eta"] - self.log_eta[idx], 0.0)',
             'reward = np.where(ok, self.log_eta[idx] - s["log_eta"], 0.0)', ENV_TESTS),
    Mutation("vector-seeds-off-by-one", "viscogym/envs/vector_env.py",
             "seeds = [None if seed is None else seed + i for i in range(n)]",
             "seeds = [None if seed is None else seed + i + 1 for i in range(n)]", ENV_TESTS),
    Mutation("verlet-friction-isotropic", "viscogym/physics/friction.py",
             "dec[i, 0] = _decay(eta[i] * chain.xi_par * h_over_m)",
             "dec[i, 0] = _decay(eta[i] * chain.xi_perp * h_over_m)"),
    Mutation("implicit-tangent-forward-bond", "viscogym/physics/friction.py",
             "    for i in range(pos.shape[0]):\n        tx, ty = unit_tangent(pos, i)\n        xi[i, 0]",
             "    for i in range(pos.shape[0]):\n        tx, ty = unit_tangent(pos, i + 1 if i < pos.shape[0] - 1 else i)"
             "\n        xi[i, 0]",
             why="friction blocks with the tangent of the next bead (forward instead of central)"),
    Mutation("observation-noise-0.7", "viscogym/envs/observations.py",
             'sensed = beat["log_eta"] + engine.noise * noise', 'sensed = beat["log_eta"] + 0.7 * engine.noise * noise',
             ENV_TESTS),
    Mutation("reward-from-sensed-eta", "viscogym/envs/engine.py",
             'reward = np.where(ok, s["log_eta"] - self.log_eta[idx], 0.0)',
             'reward = np.where(ok, s["log_eta"] + self.noise * noise - self.log_eta[idx], 0.0)', ENV_TESTS),
    Mutation("sb3-timelimit-always-true", "viscogym/envs/sb3_adapter.py",
             'infos[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])',
             'infos[i]["TimeLimit.truncated"] = True', ENV_TESTS),
    Mutation("render-upside-down", "viscogym/envs/render.py",
             "self.dy = -c[:, None]", "self.dy = c[:, None]", ENV_TESTS),
    # ---- further mistakes -----------------------------------------------------------------------
    Mutation("bond-force-1.01", "viscogym/physics/forces.py",
             "g = k * ext / ln", "g = 1.01 * k * ext / ln", why="bond force inconsistent with its energy"),
    Mutation("wave-runs-backwards", "viscogym/physics/forces.py",
             "ph = q * b - chain.omega * t", "ph = q * b + chain.omega * t"),
    Mutation("exponential-log-eta-wrong-axis", "viscogym/physics/fields.py",
             "return fp.alpha * (x * dx + y * dy)", "return fp.alpha * (x * dx - y * dy)",
             PHYSICS_TESTS + ENV_TESTS),
    Mutation("linear-field-floor-ignored", "viscogym/physics/fields.py",
             "return max(fp.floor, 1.0 + fp.alpha * s)", "return max(0.0, 1.0 + fp.alpha * s)",
             PHYSICS_TESTS + ENV_TESTS),
    Mutation("polarity-reversed", "viscogym/physics/sampling.py",
             "a = math.atan2(pos[0, 1] - pos[n - 1, 1], pos[0, 0] - pos[n - 1, 0])",
             "a = math.atan2(pos[n - 1, 1] - pos[0, 1], pos[n - 1, 0] - pos[0, 0])"),
    Mutation("beat-average-is-first-sample", "viscogym/physics/sampling.py",
             "th = acc / n_s", "th = theta_s[i, 0]", ENV_TESTS),
    Mutation("observation-cos-sin-swapped", "viscogym/envs/observations.py",
             'engine.obs[idx, 0] = beat["cos"]', 'engine.obs[idx, 0] = beat["sin"]', ENV_TESTS),
    Mutation("target-never-terminates", "viscogym/envs/engine.py",
             'terminated = ok & (s["log_eta"] >= self.log_target)', 'terminated = ok & (s["log_eta"] > 1e300)',
             ENV_TESTS),
    Mutation("vector-action-sign", "viscogym/envs/engine.py",
             "c0[idx] = self.c0_max * self.action[idx]", "c0[idx] = -self.c0_max * self.action[idx]", ENV_TESTS),
    Mutation("sb3-returns-terminal-not-reset-obs", "viscogym/envs/sb3_adapter.py",
             "obs[done_idx] = engine.obs[done_idx]", "obs[done_idx] = obs[done_idx]", ENV_TESTS),
    Mutation("verlet-first-half-kick-doubled", "viscogym/physics/verlet.py",
             "v[i, 0] += 0.5 * hm * f[i, 0]", "v[i, 0] += hm * f[i, 0]"),
    Mutation("omega1-denominator-sign", "viscogym/analysis/measure.py",
             "- direction + math.pi / 2)", "- direction - math.pi / 2)"),
    Mutation("sweep-reuses-other-functions-results", "viscogym/reproduce/sweep.py",
             'if rec.get("fn", self.fn_name) == self.fn_name:', "if True:", ("tests/reproduce",)),
    Mutation("cli-divergence-exit-status", "viscogym/utils/shell.py",
             "        print(f\"{prog}: error: {as_one_line(err)}\", file=sys.stderr)\n        return 2\n",
             "        print(f\"{prog}: error: {as_one_line(err)}\", file=sys.stderr)\n        return 1\n",
             ("tests/cli", "tests/simulation")),
    Mutation("grid-interpolation-weight", "viscogym/physics/fields.py",
             "0.5 * (3.0 * u3 - 5.0 * u2 + 2.0)", "0.5 * (3.0 * u3 - 5.0 * u2 + 2.02)",
             why="one Catmull-Rom weight off by 1 %: the interpolant no longer sums its weights to 1"),
    Mutation("gradient-turns-backwards", "viscogym/physics/fields.py",
             "return fp.dx * c - fp.dy * s, fp.dx * s + fp.dy * c", "return fp.dx * c + fp.dy * s, -fp.dx * s + fp.dy * c",
             PHYSICS_TESTS + ENV_TESTS, why="field.rotation_rate turns the gradient clockwise"),
    Mutation("landscape-bonus-dropped", "viscogym/envs/engine.py",
             "reward += np.where(top, self.scene.env.top_bonus, 0.0)", "reward += 0.0", ENV_TESTS,
             why="reaching the landscape's top ends the episode but pays nothing"),
)


def copy_repository(dest: Path) -> Path:
    """The tracked files of the repository (and the test files not yet committed) copied to dest."""
    files = subprocess.run(["git", "ls-files", "--cached", "--others", "--exclude-standard"], cwd=ROOT,
                           check=True, capture_output=True, text=True).stdout.split()
    for rel in files:
        src = ROOT / rel
        if src.is_file():
            (dest / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest / rel)
    return dest


FAILED = re.compile(r"^(?:FAILED|ERROR) (\S+)", re.M)


def run_tests(repo: Path, tests, full: bool, cache_root: Path) -> tuple[int, list[str], float]:
    """(pytest exit status, the failed test ids, seconds) of the tests in the copy ``repo``."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache_root / fingerprint_of(repo)), PYTHONPATH=str(repo))
    args = [sys.executable, "-m", "pytest", "-q", "-rfE", "-p", "no:cacheprovider", "--no-cov", "-n", "0", "--maxfail=3",
            "--ignore=tests/regression"]
    args += ["tests"] if full else list(tests)
    t0 = time.perf_counter()
    proc = subprocess.run(args, cwd=repo, env=env, capture_output=True, text=True)
    return proc.returncode, FAILED.findall(proc.stdout), time.perf_counter() - t0


def fingerprint_of(repo: Path) -> str:
    """The source fingerprint of the copy (computed by the copy's own fingerprint module)."""
    out = subprocess.run([sys.executable, "-c", "from viscogym.utils.fingerprint import source_fingerprint as f; "
                          "print(f())"], cwd=repo, env=dict(os.environ, PYTHONPATH=str(repo)),
                         check=True, capture_output=True, text=True)
    return out.stdout.strip()


def apply(repo: Path, m: Mutation) -> str:
    """Apply m in the copy; returns the original text of the file."""
    path = repo / m.path
    text = path.read_text()
    if m.old not in text:
        raise SystemExit(f"mutation {m.name}: {m.old!r} not found in {m.path} (the code changed: update the mutation)")
    path.write_text(text.replace(m.old, m.new, 1))
    return text


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m tests.mutation", description=__doc__.split("\n\n")[0])
    parser.add_argument("--only", nargs="+", metavar="NAME", help="run only these mutations")
    parser.add_argument("--full", action="store_true", help="run the whole suite for every mutation")
    parser.add_argument("--list", action="store_true", help="list the mutations and exit")
    parser.add_argument("--keep", metavar="DIR", help="work in DIR (kept) instead of a temporary folder")
    args = parser.parse_args(argv)
    chosen = [m for m in MUTATIONS if not args.only or m.name in args.only]
    if args.list or not chosen:
        for m in MUTATIONS:
            print(f"{m.name:<40} {m.path:<34} {m.why}")
        return 0 if args.list else 2
    work = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="viscogym-mutation-"))
    work.mkdir(parents=True, exist_ok=True)
    repo = copy_repository(work / "repo")
    cache_root = work / "numba-cache"
    rows = []
    print(f"{len(chosen)} mutations in {repo}", flush=True)
    try:
        for m in chosen:
            original = apply(repo, m)
            try:
                status, failed, wall = run_tests(repo, m.tests, args.full, cache_root)
            finally:
                (repo / m.path).write_text(original)
            caught = status != 0 and bool(failed)
            rows.append((m, caught, failed, wall, status))
            print(f"{'caught ' if caught else 'MISSED '} {m.name:<40} {wall:6.0f} s  "
                  f"{', '.join(failed[:3]) if failed else f'(pytest exit status {status})'}", flush=True)
    finally:
        if not args.keep:
            shutil.rmtree(work, ignore_errors=True)
    missed = [m.name for m, caught, *_ in rows if not caught]
    print()
    print(f"{'mutation':<40} {'caught':<7} first tests that failed")
    for m, caught, failed, _, _ in rows:
        print(f"{m.name:<40} {'yes' if caught else 'NO':<7} {'; '.join(t.split('::')[-1] for t in failed[:3])}")
    print(f"\n{len(rows) - len(missed)} of {len(rows)} mutations caught" + (f"; missed: {', '.join(missed)}" if missed else ""))
    return 0 if not missed else 1


if __name__ == "__main__":
    sys.exit(main())
