"""The baselines: heuristics against passive, checkpoint resume, the shipped policies, the comparison."""
import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:          # baselines/ is run from the repository root, not installed
    sys.path.insert(0, str(ROOT))

from baselines import compare  # noqa: E402
from baselines import policies as P  # noqa: E402
from baselines.evaluation import EVAL_SEED, mean_ci, rollout  # noqa: E402

SHIPPED = ROOT / "baselines" / "policies"
RESULTS = ROOT / "baselines" / "results"


def test_policies_share_the_interface_single_and_batch():
    obs = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.1]], dtype=np.float32)
    for policy in (P.Passive(), P.HeadingSteering(), P.SensingSteering()):
        policy.reset(2)
        a = policy.act_batch(obs)
        assert a.shape == (2, 1) and a.dtype == np.float32 and np.all(np.abs(a) <= 1)
        policy.reset(1)
        assert policy.act(obs[0]).shape == (1,)
    # heading +x, target +y: anticlockwise turn, C0 < 0, negative action at full rate
    assert P.HeadingSteering().act(obs[0])[0] == -1.0
    # the batch version of the sensing heuristic equals the single-env version row by row
    rng = np.random.default_rng(0)
    seq = rng.normal(size=(12, 3, 3)).astype(np.float32)
    batch = P.SensingSteering()
    batch.reset(3)
    singles = [P.SensingSteering() for _ in range(3)]
    for s in singles:
        s.reset(1)
    for obs_t in seq:
        a = batch.act_batch(obs_t)
        for i, s in enumerate(singles):
            assert s.act(obs_t[i])[0] == a[i, 0]


def _paired(policy, env_id, episodes=8, beats=80):
    passive = rollout(P.Passive(), env_id, episodes=episodes, seed=EVAL_SEED, beats=beats)
    other = rollout(policy, env_id, episodes=episodes, seed=EVAL_SEED, beats=beats)
    return passive, other


def test_heuristic_beats_passive_on_viscotaxis():
    # the same 8 seeded episodes (80 beats): passive returns are bimodal (swimmers that start
    # downwards reach the floor of the field), so compare episode by episode
    passive, steer = _paired(P.HeadingSteering(), "Viscotaxis-v0")
    p, h = passive.returns(), steer.returns()
    assert np.all(h >= p)
    assert h.mean() > p.mean() + 0.5
    assert mean_ci(h)[0] - mean_ci(h)[1] > p.mean()
    assert np.all(np.isfinite(steer.beats_to_heading()))


def test_sensing_heuristic_beats_passive_on_random_gradient():
    env_id = "ViscotaxisRandomGradient-v0"
    passive, sensing = _paired(P.SensingSteering(), env_id)
    p, s = passive.returns(), sensing.returns()
    assert np.all(s >= p - 0.05)          # exploring costs a little where passive already heads up
    assert s.mean() > p.mean() + 0.5
    assert mean_ci(s)[0] - mean_ci(s)[1] > p.mean()
    assert np.all(np.isfinite(sensing.beats_to_heading()))
    # it found the gradient without reading it: the estimated direction is close to the true one
    pol = P.SensingSteering()
    rollout(pol, env_id, episodes=8, seed=EVAL_SEED, beats=40)
    est = np.arctan2(pol.gradient[:, 1], pol.gradient[:, 0])
    err = np.abs(P.wrap(est - sensing.direction))
    assert np.all(err < np.radians(15)) and np.median(err) < np.radians(3)


def _train(run_dir, timesteps, env=None):
    cmd = [sys.executable, "-m", "baselines.train", "--env", "Viscotaxis-v0", "--seed", "3", "--no-progress",
           "--run-dir", str(run_dir), "--timesteps", str(timesteps), "--set", "n_envs=4", "--set", "n_steps=16",
           "--set", "batch_size=32", "--set", "n_epochs=1", "--set", "checkpoint_every=64",
           "--set", "env_kwargs={max_beats: 20}"]
    return subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def test_training_resumes_from_the_last_checkpoint(tmp_path):
    run_dir = tmp_path / "run"
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    proc = _train(run_dir, 100_000, env)              # far more than we let it do
    ckpts = run_dir / "checkpoints"
    deadline = time.time() + 90
    def saved():
        return [int(p.stem.split("_")[1]) for p in ckpts.glob("ckpt_*.zip") if p.stem.split("_")[1].isdigit()]

    while time.time() < deadline and len(saved()) < 2:
        assert proc.poll() is None, proc.stdout.read()
        time.sleep(0.2)
    proc.send_signal(signal.SIGKILL)                    # a hard kill: no chance to clean up
    proc.wait()
    steps = max(saved())
    assert steps >= 128
    before = list(csv.DictReader(open(run_dir / "progress.csv")))
    target = steps + 128
    proc = _train(run_dir, target, env)
    out, _ = proc.communicate(timeout=120)
    assert proc.returncode == 0, out
    assert f"resuming from ckpt_{steps}.zip at {steps} timesteps" in out
    meta = json.loads((run_dir / "model.json").read_text())
    assert meta["timesteps"] == target
    assert {"python", "numpy", "torch", "stable_baselines3", "gymnasium", "viscogym", "numba"} <= set(meta["versions"])
    assert meta["seed"] == 3
    rows = list(csv.DictReader(open(run_dir / "progress.csv")))
    t = [int(r["timesteps"]) for r in rows]
    w = [float(r["wall_s"]) for r in rows]
    assert t == sorted(t) and len(set(t)) == len(t) and t[-1] == target
    assert w == sorted(w)
    kept = [r for r in before if int(r["timesteps"]) <= steps]
    assert rows[:len(kept)] == kept                    # the curve up to the checkpoint is kept as it was


def _shipped_models():
    return [(env_id, z) for env_id in compare.ENVS for z in sorted((SHIPPED / env_id).glob("seed*.zip"))]


@pytest.mark.skipif(not (RESULTS / "episodes.csv").exists(), reason="no shipped results")
def test_shipped_policies_reproduce_their_evaluation():
    from baselines.train import set_torch_threads

    set_torch_threads(1)
    models = _shipped_models()
    assert len(models) >= 6                           # 3 seeds per env
    with open(RESULTS / "episodes.csv", newline="") as fh:
        stored = {(r["env_id"], r["policy"], int(r["episode"])): float(r["return"]) for r in csv.DictReader(fh)}
    n = 3
    for env_id, z in models:
        name = f"ppo {z.stem}"
        ep = rollout(compare.load_ppo(name, z), env_id, episodes=n, seed=EVAL_SEED)
        ref = np.array([stored[(env_id, name, i)] for i in range(n)])
        # bit for bit at the reference batch of 100 episodes (python -m baselines.compare --shipped);
        # here a batch of 3, where torch's matrix products may round differently (~1e-9)
        np.testing.assert_allclose(ep.returns(), ref, rtol=0, atol=1e-6, err_msg=f"{env_id} {name}")


def test_comparison_writes_its_table_and_plots(tmp_path):
    status = compare.run("shipped", ["Viscotaxis-v0"], episodes=2, seed=EVAL_SEED, beats=6, out=tmp_path,
                         root=SHIPPED)
    assert status == 0
    with open(tmp_path / "comparison.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    names = [r["policy"] for r in rows]
    assert names[:3] == ["passive", "heuristic", "sensing"]
    for f in ("comparison.csv", "episodes.csv", "trajectories_Viscotaxis-v0.png", "actions_Viscotaxis-v0.png"):
        assert (tmp_path / f).stat().st_size > 0
    if any(n.startswith("ppo") for n in names):
        assert (tmp_path / "learning_curves.png").stat().st_size > 0


def test_sb3_policy_rebuilds_the_training_observations():
    """SB3Policy on the raw observations acts exactly as the model on the training VecEnv stack
    (rate feature, frame stack, episode boundaries included)."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecEnvWrapper, VecFrameStack

    from baselines.wrappers import VecSensedFeatures
    from viscogym.envs.sb3_adapter import SB3VecEnv

    class Tap(VecEnvWrapper):
        def reset(self):
            self.obs = self.venv.reset()
            self.dones = np.ones(self.num_envs, dtype=bool)
            return self.obs

        def step_wait(self):
            self.obs, r, self.dones, infos = self.venv.step_wait()
            return self.obs, r, self.dones, infos

    for egocentric in (False, True):
        tap = Tap(SB3VecEnv("ViscotaxisRandomGradient-v0", num_envs=3, max_beats=4))
        venv = VecFrameStack(VecSensedFeatures(tap, 10.0, egocentric), n_stack=3)
        model = PPO("MlpPolicy", venv, n_steps=8, batch_size=8, seed=0, device="cpu")
        venv.seed(11)
        policy = P.SB3Policy(model, frame_stack=3, eta_rate=10.0, egocentric=egocentric)
        policy.reset(3)
        obs = venv.reset()
        rng = np.random.default_rng(1)
        for _ in range(11):
            policy.reset_envs(tap.dones)
            expected, _ = model.predict(obs, deterministic=True)
            got = policy.act_batch(tap.obs)
            np.testing.assert_array_equal(got, np.clip(expected, -1, 1))
            obs, _, _, _ = venv.step(rng.uniform(-1, 1, (3, 1)).astype(np.float32))
