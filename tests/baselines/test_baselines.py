"""The baselines: heuristics against passive, the hyperparameter file, the shared wrapper stack,
checkpoint resume and the training lock, the shipped agents, the comparison and its check.

``baselines`` is imported as the installed package (``pip install -e .`` or ``pip install .``),
never from the repository root on ``sys.path``.
"""
import csv
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")
pytest.importorskip("yaml")

from baselines import compare  # noqa: E402
from baselines import policies as P  # noqa: E402
from baselines import train as T  # noqa: E402
from baselines.evaluation import EVAL_SEED, mean_ci, rollout  # noqa: E402
from viscogym.utils.angles import wrap  # noqa: E402

SHIPPED = compare.SHIPPED_DIR
RESULTS = compare.RESULTS_DIR


def _env_without_pythonpath():
    """The environment for a subprocess that must find ``baselines`` as an installed package."""
    return {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}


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
    # exploring costs a little where passive already heads up: up to 0.25 L of climb, 0.1 in ln eta
    assert np.all(s >= p - 0.1)
    assert s.mean() > p.mean() + 0.5
    assert mean_ci(s)[0] - mean_ci(s)[1] > p.mean()
    assert np.all(np.isfinite(sensing.beats_to_heading()))


@pytest.mark.slow
def test_sensing_heuristic_finds_the_gradient_direction():
    """It finds the gradient without reading it: after 40 beats the estimated direction is close to
    the true one, as a statement about the population of episodes, not about particular seeds.

    The error of an episode is a deterministic function of its start (no sensing noise). Measured
    on 100 episodes at reset seeds 1000000.. and 2000000.. (package 0.2.0: exponential field, dead
    reckoning at the swimmer's own speed at the sensed eta): median 0.66 and 0.65 degrees, mean 0.89
    and 0.88, maximum 2.5 and 2.5 (0.1.0, linear field and a constant assumed speed: median 0.6
    and 0.8, mean 3.9 and 4.2, maximum 22; a constant speed in the exponential field: mean 11). A
    bound on every episode holds only for the seeds it was measured on. Asserted, on 100 episodes:

    - the mean error is below 10 degrees (a direction 10 degrees off still climbs at cos 10 = 98.5 %
      of the rate) by at least 4 standard errors of the mean (one-sided, > 99.99 % for the
      near-normal mean of 100 bounded errors; measured: 0.89 +- 0.043);
    - the median error is below 3 degrees by a sign test: if the median were 3 degrees or more,
      at least 66 of 100 episodes below 3 degrees would happen with probability < 0.001.
    """
    env_id = "ViscotaxisRandomGradient-v0"
    n = 100
    pol = P.SensingSteering()
    ep = rollout(pol, env_id, episodes=n, seed=EVAL_SEED, beats=40)
    est = np.arctan2(pol.gradient[:, 1], pol.gradient[:, 0])
    err = np.degrees(np.abs(wrap(est - ep.direction)))
    mean, se = err.mean(), err.std(ddof=1) / np.sqrt(n)
    assert mean + 4 * se < 10.0, (mean, se)
    assert np.sum(err < 3.0) >= 66, np.sort(err)


# ------------------------------------------------------------------------- hyperparameters, package
def test_hyperparameter_file_has_a_section_per_env_and_matches_the_shipped_agents():
    """hyperparams/ppo.yml (RL Zoo's layout: top-level keys are env ids) is what the shipped agents
    were trained with: their seed<k>.json records the section as train.py read it."""
    import yaml

    assert T.config_path("ppo") == T.HYPERPARAMS_DIR / "ppo.yml"
    data = yaml.safe_load(T.config_path("ppo").read_text())
    assert set(compare.ENVS) <= set(data)
    for env_id in compare.ENVS:
        cfg = T.load_config(env_id)
        assert cfg["algo"] == "ppo" and "budget" not in cfg
        metas = sorted((SHIPPED / env_id).glob("seed*.json"))
        assert len(metas) == 3
        for meta in metas:
            assert json.loads(meta.read_text())["config"] == cfg, meta
        small = T.load_config(env_id, budget=True)
        assert small["n_timesteps"] < cfg["n_timesteps"]
    # hyperparams/ppo_lstm.yml (RecurrentPPO): the same for its sections and shipped agents
    lstm = yaml.safe_load(T.config_path("ppo_lstm").read_text())
    assert "ViscotaxisEgocentric-v0" in lstm
    for env_id in lstm:
        cfg = T.load_config(env_id, algo="ppo_lstm")
        assert cfg["algo"] == "ppo_lstm" and cfg["policy"] == "MlpLstmPolicy" and "budget" not in cfg
        metas = sorted((SHIPPED / env_id).glob("ppo_lstm_seed*.json"))
        assert len(metas) == 3, env_id
        for meta in metas:
            assert json.loads(meta.read_text())["config"] == cfg, meta
    with pytest.raises(SystemExit, match="no section"):
        T.load_config("NoSuchEnv-v0")
    with pytest.raises(SystemExit, match="normalize"):
        T.load_config("Viscotaxis-v0", overrides=["normalize=true"])


def test_throughput_file_changes_only_the_cost_of_an_update_and_the_model():
    """hyperparams/ppo_throughput.yml's Viscotaxis-v0 section is ppo.yml's with the orientation
    model and a cheaper update: the same 4096 beats per rollout, split into whole minibatches."""
    fast = T.load_config("Viscotaxis-v0", T.HYPERPARAMS_DIR / "ppo_throughput.yml")
    shipped = T.load_config("Viscotaxis-v0")
    changed = {k for k in set(fast) | set(shipped) if fast.get(k) != shipped.get(k)}
    assert changed == {"n_envs", "n_steps", "batch_size", "n_epochs", "torch_threads", "env_kwargs"}
    assert fast["env_kwargs"] == {"model": "spp"}
    assert fast["n_envs"] * fast["n_steps"] == shipped["n_envs"] * shipped["n_steps"] == 4096
    assert (fast["n_envs"] * fast["n_steps"]) % fast["batch_size"] == 0


def test_installed_package_finds_its_data_from_another_directory(tmp_path):
    """From a directory that is not the repository (cwd = tmp_path, no PYTHONPATH), the package
    finds its hyperparameter file, its trained agents and its reference table."""
    script = r"""
import json, sys
from pathlib import Path
import baselines
from baselines import compare, train
from baselines.policies import SB3Agent

pkg = Path(baselines.__file__).resolve().parent
repo = Path(sys.argv[1]).resolve()          # the source checkout must not be on the path
assert Path.cwd().resolve() != repo
assert not any(Path(p or ".").resolve() == repo for p in sys.path), sys.path
out = {"hyperparams": str(train.config_path("ppo")), "sections": {}, "agents": {}}
for env_id in compare.ENVS:
    out["sections"][env_id] = train.load_config(env_id)["n_envs"]
    models = compare.ppo_models(env_id, "shipped", compare.SHIPPED_DIR)
    out["agents"][env_id] = [str(z) for _, z, _ in models]
    agent = SB3Agent.load(models[0][1])
    assert agent.config == train.load_config(env_id)
out["table"] = (compare.RESULTS_DIR / "comparison.csv").is_file()
out["pkg"] = str(pkg)
print(json.dumps(out))
"""
    repo = Path(__file__).resolve().parents[2]
    res = subprocess.run([sys.executable, "-c", script, str(repo)], cwd=tmp_path, env=_env_without_pythonpath(),
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    out = json.loads(res.stdout.strip().splitlines()[-1])
    pkg = out["pkg"]
    assert out["hyperparams"] == os.path.join(pkg, "hyperparams", "ppo.yml")
    assert out["sections"] == {env_id: 64 for env_id in compare.ENVS}
    for env_id, zips in out["agents"].items():
        names = ["seed0.zip", "seed1.zip", "seed2.zip"]
        if env_id == "ViscotaxisEgocentric-v0":
            names += ["ppo_lstm_seed0.zip", "ppo_lstm_seed1.zip", "ppo_lstm_seed2.zip"]
        assert [os.path.basename(z) for z in zips] == names
        assert all(z.startswith(os.path.join(pkg, "trained", env_id)) for z in zips)
    assert out["table"]
    # the command line too: --help of both entry points from that directory
    for module in ("baselines.train", "baselines.compare"):
        res = subprocess.run([sys.executable, "-m", module, "--help"], cwd=tmp_path, env=_env_without_pythonpath(),
                             capture_output=True, text=True, timeout=120)
        assert res.returncode == 0 and "usage" in res.stdout, res.stderr


# --------------------------------------------------------------------------------- wrapper stack
def test_evaluation_and_training_build_the_same_wrapper_stack():
    """The agent's evaluation VecEnv (SB3Agent.make_env) and the training VecEnv (train.make_env)
    are the same stack, SB3VecEnv -> VecMonitor -> VecSensedFeatures -> VecFrameStack, and give the
    same observations for the same seeded episodes (episode boundaries included), on which the
    model acts the same; the stack holds the features of the raw observations, the last k of them,
    oldest first, zeros before an episode's first one."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecEnvWrapper, VecFrameStack, VecMonitor

    from baselines.wrappers import SensedFeatures, VecSensedFeatures
    from viscogym.envs.sb3_adapter import SB3VecEnv

    env_id, n, k, beats = "ViscotaxisRandomGradient-v0", 3, 3, 4
    for egocentric in (False, True):
        cfg = {**T.load_config(env_id), "n_envs": n, "frame_stack": k, "eta_rate": 10.0, "egocentric": egocentric,
               "env_kwargs": {"max_beats": beats}}
        train_env = T.make_env(env_id, cfg, seed=11)
        layers, v = [], train_env
        while isinstance(v, VecEnvWrapper):
            layers.append(type(v))
            v = v.venv
        assert layers == [VecFrameStack, VecSensedFeatures, VecMonitor] and isinstance(v, SB3VecEnv)
        model = PPO("MlpPolicy", train_env, n_steps=8, batch_size=8, seed=0, device="cpu")
        agent = P.SB3Agent(model, cfg)
        eval_env = agent.make_env(env_id, n, seed=11)
        train_env.seed(11)
        assert eval_env.observation_space == train_env.observation_space == model.observation_space
        obs_t, obs_e = train_env.reset(), eval_env.reset()
        raw = train_env.unwrapped.engine.obs.copy()
        features = SensedFeatures(n, 10.0, egocentric)
        stack = np.zeros((n, k, features.width), dtype=np.float32)
        start = np.ones(n, dtype=bool)
        rng = np.random.default_rng(1)
        boundaries = 0
        for step in range(11):
            np.testing.assert_array_equal(obs_e, obs_t)
            # the stack, rebuilt independently from the raw observations of the adapter
            stack[start] = 0.0
            stack = np.roll(stack, -1, axis=1)
            stack[:, -1] = features(raw, start)
            np.testing.assert_array_equal(obs_t, stack.reshape(n, -1))
            expected, _ = model.predict(obs_t, deterministic=True)
            got = agent.predict(obs_e, start)
            np.testing.assert_array_equal(got, np.clip(expected, -1, 1))
            actions = rng.uniform(-1, 1, (n, 1)).astype(np.float32)
            obs_t, _, dones_t, _ = train_env.step(actions)
            obs_e, _, dones_e, _ = eval_env.step(actions)
            np.testing.assert_array_equal(dones_e, dones_t)
            raw = train_env.unwrapped.engine.obs.copy()
            start = dones_t
            assert not start.any() or (step + 1) % beats == 0
            boundaries += bool(start.all())
        assert boundaries == 2                           # two episode boundaries crossed (beats 4 and 8)
        train_env.close()
        eval_env.close()
    # every shipped agent: the stack built from its recorded config is the one its model was trained on
    for env_id, z in _shipped_models():
        agent = compare.load_ppo(z.stem, z)
        venv = agent.make_env(env_id, 1)
        assert venv.observation_space == agent.model.observation_space, z
        cfg = agent.config          # frames x (the env's observation, or the features of eta_rate)
        width = 6 if env_id == "ViscotaxisEgocentric-v0" else 3
        if cfg.get("eta_rate"):
            width = 3 if cfg.get("egocentric") else 4
        assert venv.observation_space.shape == (int(cfg["frame_stack"]) * width,), z
        venv.close()
    assert compare.load_ppo("x", SHIPPED / "ViscotaxisRandomGradient-v0" / "seed0.zip").model.observation_space.shape \
        == (16 * 3,)
    assert compare.load_ppo("x", SHIPPED / "ViscotaxisEgocentric-v0" / "seed0.zip").model.observation_space.shape \
        == (8 * 6,)
    assert compare.load_ppo("x", SHIPPED / "ViscotaxisEgocentric-v0" / "ppo_lstm_seed0.zip").model.observation_space \
        .shape == (6,)


def test_agents_play_the_same_episodes_as_the_hand_made_policies():
    """An SB3Agent is evaluated on its own VecEnv (the training stack), a hand-made policy on the
    native vector env: with the same seed the episodes are the same. A stand-in model that acts as
    a hand-made policy on the raw observations (a config without features and frame stack) records
    exactly the episodes of that policy: starts, gradient directions, paths, actions, lengths and the
    env's float64 rewards (the adapter hands SB3 float32 ones; the returns must not see them)."""
    class AsModel:
        def __init__(self, policy):
            self.policy, self.hand_made = type("NoLSTM", (), {})(), policy

        def predict(self, obs, deterministic=True):
            if self.hand_made.num_envs != len(obs):
                self.hand_made.reset(len(obs))
            return self.hand_made.act_batch(obs), None

    for env_id, make in (("Viscotaxis-v0", P.HeadingSteering), ("ViscotaxisRandomGradient-v0", P.SensingSteering)):
        agent = P.SB3Agent(AsModel(make()), {"n_envs": 64}, name=make.name)
        got = rollout(agent, env_id, episodes=4, seed=EVAL_SEED, beats=30)
        ref = rollout(make(), env_id, episodes=4, seed=EVAL_SEED, beats=30)
        for field in ("com", "theta", "action", "reward", "direction", "length", "diverged"):
            np.testing.assert_array_equal(getattr(got, field), getattr(ref, field), err_msg=f"{env_id} {field}")
        assert got.reward.dtype == np.float64 and np.any(got.reward != got.reward.astype(np.float32))
        assert got.policy == ref.policy and np.array_equal(got.returns(), ref.returns())


# -------------------------------------------------------------------------------- training runs
def _train_cmd(run_dir, timesteps):
    return [sys.executable, "-m", "baselines.train", "--env", "Viscotaxis-v0", "--seed", "3", "--no-progress",
           "--run-dir", str(run_dir), "--timesteps", str(timesteps), "--set", "n_envs=4", "--set", "n_steps=16",
           "--set", "batch_size=32", "--set", "n_epochs=1", "--set", "checkpoint_every=64",
           "--set", "env_kwargs={max_beats: 20}"]


def _train(run_dir, timesteps, cwd):
    return subprocess.Popen(_train_cmd(run_dir, timesteps), cwd=cwd, env=_env_without_pythonpath(),
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


@pytest.mark.slow
def test_training_lock_refuses_a_second_trainer(tmp_path):
    """A second trainer on a live trainer's run directory, even with --fresh, refuses with one line
    naming the first one's pid and touches nothing; the first trains on. (Resume after kills:
    tests/reliability/test_train_faults.py.)"""
    run_dir = tmp_path / "run"
    first = _train(run_dir, 100_000, tmp_path)
    lock = run_dir / "train.lock"
    ckpts = run_dir / "checkpoints"
    try:
        deadline = time.time() + 180
        while time.time() < deadline and not list(ckpts.glob("ckpt_*.zip")):
            assert first.poll() is None, first.stdout.read()
            time.sleep(0.1)
        assert json.loads(lock.read_text())["pid"] == first.pid
        second = subprocess.run(_train_cmd(run_dir, 100_000) + ["--fresh"], cwd=tmp_path,
                                env=_env_without_pythonpath(), capture_output=True, text=True, timeout=180)
        assert second.returncode == 2, second.stderr
        assert second.stderr.count("\n") == 1 and f"process {first.pid} is training here" in second.stderr
        assert first.poll() is None                    # the first one trains on, its files in place
        assert (run_dir / "run.json").exists() and (run_dir / "progress.csv").exists()
        assert list(ckpts.glob("ckpt_*.zip"))
        assert json.loads(lock.read_text())["pid"] == first.pid
    finally:
        first.kill()
        first.wait()


# ------------------------------------------------------------------------------ shipped agents
def _shipped_models():
    return [(env_id, z) for env_id in compare.ENVS for _, z, _ in compare.ppo_models(env_id, "shipped", SHIPPED)]


@pytest.mark.skipif(not (RESULTS / "episodes.csv").exists(), reason="no shipped results")
def test_shipped_policies_reproduce_their_evaluation():
    from baselines.train import set_torch_threads

    set_torch_threads(1)
    models = _shipped_models()
    assert len(models) >= 15                          # 3 seeds per env and algorithm
    with open(RESULTS / "episodes.csv", newline="") as fh:
        stored = {(r["env_id"], r["policy"], int(r["episode"])): float(r["return"]) for r in csv.DictReader(fh)}
    n = 3
    names = {z: name for env_id in compare.ENVS for name, z, _ in compare.ppo_models(env_id, "shipped", SHIPPED)}
    for env_id, z in models:
        name = names[z]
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
    assert names[:4] == ["passive", "constant", "heuristic", "sensing"]
    for f in ("comparison.csv", "episodes.csv", "trajectories_Viscotaxis-v0.png", "actions_Viscotaxis-v0.png"):
        assert (tmp_path / f).stat().st_size > 0
    if any(n.startswith("ppo") for n in names):
        assert (tmp_path / "learning_curves.png").stat().st_size > 0


def _change_one_field(src, dst, row=3, field="return_mean", factor=1.01):
    """Copy the table src to dst with one float field multiplied by ``factor``; returns the row key."""
    with open(src, newline="") as fh:
        rows = list(csv.DictReader(fh))
        fields = list(rows[0])
    rows[row][field] = repr(float(rows[row][field]) * factor)
    with open(dst, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=fields)
        w.writeheader()
        w.writerows(rows)
    return rows[row]["env_id"], rows[row]["policy"]


def test_the_check_finds_one_changed_field_of_the_shipped_table(tmp_path):
    reference = RESULTS / "comparison.csv"
    same = tmp_path / "same.csv"
    shutil.copyfile(reference, same)
    ok, msg = compare.check_against(reference, same)
    assert ok, msg
    assert msg.startswith("every number") and "bit for bit" in msg
    rounded = tmp_path / "rounded.csv"                # another machine's rounding: passes, and is listed
    key = _change_one_field(reference, rounded, factor=1 + 1e-9)
    ok, msg = compare.check_against(reference, rounded)
    assert ok, msg
    assert f"{key} return_mean:" in msg and "within" in msg
    changed = tmp_path / "changed.csv"                # a regression of 1 %: fails
    key = _change_one_field(reference, changed)
    ok, msg = compare.check_against(reference, changed)
    assert not ok
    assert [line for line in msg.splitlines() if line.startswith("FAIL")] == [
        line for line in msg.splitlines() if f"{key} return_mean:" in line]


@pytest.mark.slow
def test_compare_shipped_exits_nonzero_when_the_reference_differs(tmp_path):
    """python -m baselines.compare --shipped exits with status 1 when a field of the table it checks
    against differs (here a small setting and --reference; the shipped table itself is checked the
    same way by the full run, which takes minutes), and with 0 when it matches."""
    small = ["--shipped", "--env", "Viscotaxis-v0", "--episodes", "2", "--beats", "6", "--no-progress"]
    assert compare.main(small + ["--out", str(tmp_path / "first")]) == 0
    table = tmp_path / "first" / "comparison.csv"
    changed = tmp_path / "changed.csv"
    _change_one_field(table, changed, row=4)           # ppo seed0
    res = subprocess.run([sys.executable, "-m", "baselines.compare", *small, "--out", str(tmp_path / "second"),
                          "--reference", str(changed)], cwd=tmp_path, env=_env_without_pythonpath(),
                         capture_output=True, text=True, timeout=600)
    assert res.returncode == 1, res.stdout + res.stderr
    assert "MISMATCH" in res.stdout and "('Viscotaxis-v0', 'ppo seed0') return_mean:" in res.stdout
    # the second run reproduced the first one: the unchanged table passes
    assert compare.main(small + ["--out", str(tmp_path / "third"), "--reference", str(table)]) == 0


def test_compare_runs_reads_training_run_folders(tmp_path):
    """``compare --runs DIR`` evaluates the models of DIR/<env-id>/seed<k>/model.zip (the layout
    baselines.train writes), through their metadata (no unpickling): a shipped agent laid out as a
    run is found, evaluated and given its row."""
    run = tmp_path / "runs" / "Viscotaxis-v0" / "seed0"
    run.mkdir(parents=True)
    shutil.copy(SHIPPED / "Viscotaxis-v0" / "seed0.zip", run / "model.zip")
    shutil.copy(SHIPPED / "Viscotaxis-v0" / "seed0.json", run / "model.json")
    shutil.copy(SHIPPED / "Viscotaxis-v0" / "seed0.csv", run / "progress.csv")
    out = tmp_path / "out"
    assert compare.main(["--runs", str(tmp_path / "runs"), "--env", "Viscotaxis-v0", "--episodes", "2",
                         "--beats", "3", "--no-progress", "--out", str(out)]) == 0
    with open(out / "comparison.csv", newline="") as fh:
        names = [row["policy"] for row in csv.DictReader(fh)]
    assert "PPO seed0" in names or "ppo seed0" in names, names


@pytest.mark.bad_input(
    'an agent\'s metadata whose `env_id` is not a registered viscogym id (`"module:Viscotaxis-v0"` '
    'would make gymnasium import `module`), or names another env than the one asked for',
    '`SB3Agent.load`, `baselines.replay`, `compare`',
    '`ValueError` naming the file, the value and the allowed ids, before any env is made '
    '(`tests/baselines/test_baselines.py::test_an_agents_metadata_cannot_name_code_to_import`)',
    section='training')
def test_an_agents_metadata_cannot_name_code_to_import(tmp_path, monkeypatch):
    """gymnasium imports the module of an env id "module:Id": an agent's metadata that names one is
    refused before any env is made, and so is an agent of another env than the one asked for."""
    zip_path = tmp_path / "seed0.zip"
    shutil.copy(SHIPPED / "Viscotaxis-v0" / "seed0.zip", zip_path)
    meta = json.loads((SHIPPED / "Viscotaxis-v0" / "seed0.json").read_text())
    marker = tmp_path / "ran"
    (tmp_path / "evilmod.py").write_text(f"open({str(marker)!r}, 'w').write('x')\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    (tmp_path / "seed0.json").write_text(json.dumps({**meta, "env_id": "evilmod:Viscotaxis-v0"}))
    with pytest.raises(ValueError, match="not a viscogym environment id"):
        P.SB3Agent.load(zip_path)
    assert not marker.exists()
    (tmp_path / "seed0.json").write_text(json.dumps(meta))
    with pytest.raises(ValueError, match="trained on Viscotaxis-v0, not on ViscotaxisNoisy-v0"):
        P.SB3Agent.load(zip_path, env_id="ViscotaxisNoisy-v0")
    assert P.SB3Agent.load(zip_path, env_id="Viscotaxis-v0").name == "seed0"
