"""The Gymnasium environments: registration, API checkers, seeding, the native vector env, the
SB3 adapter, rendering, divergence handling and the passive benchmark through the environment."""
import math
import warnings

import gymnasium as gym
import numpy as np
import pytest

import viscogym
from viscogym.analysis import fits as analysis
from viscogym.envs.env import ViscotaxisEnv
from viscogym.envs.engine import LOG_ETA_BOUND, log_viscosity
from viscogym.physics.fields import viscosity_at
from viscogym.envs.registration import ENVIRONMENTS
from viscogym.simulation.scene import SceneError, load_scene
from viscogym.simulation.swimmers import Swimmers
from viscogym.envs.vector_env import ViscotaxisVectorEnv

IDS = list(ENVIRONMENTS)
FAST = {"max_beats": 6}           # short episodes keep the tests fast


def _actions(steps, num=None, seed=0):
    shape = (steps, 1) if num is None else (steps, num, 1)
    return np.random.default_rng(seed).uniform(-1, 1, shape).astype(np.float32)


def _run_single(env, seed, actions):
    """Observations, rewards, terminated, truncated of a single env under NEXT_STEP-style resets."""
    obs, _ = env.reset(seed=seed)
    out = [(obs, 0.0, False, False)]
    again = False
    for a in actions:
        if again:
            obs, _ = env.reset()
            out.append((obs, 0.0, False, False))
            again = False
            continue
        obs, r, te, tr, _ = env.step(a)
        out.append((obs, r, te, tr))
        again = te or tr
    return out


# ------------------------------------------------------------------------------- registration
def test_every_id_is_registered_from_its_scene_file():
    for env_id, scene in ENVIRONMENTS.items():
        spec = gym.spec(env_id)
        assert spec.kwargs == {"scene": scene}
        assert spec.vector_entry_point == "viscogym.envs.vector_env:ViscotaxisVectorEnv"
        load_scene(scene)  # shipped and valid
    assert isinstance(gym.make("Viscotaxis-v0").unwrapped, ViscotaxisEnv)
    assert isinstance(gym.make("viscogym:Viscotaxis-v0").unwrapped, ViscotaxisEnv)


def test_scene_files_define_the_variants():
    base = gym.make("Viscotaxis-v0").unwrapped.scene
    assert (base.field.kind, base.field.alpha, base.field.floor) == ("linear", 0.4, 0.05)
    assert base.field.direction == pytest.approx(math.pi / 2)
    assert base.integrator.kind == "implicit" and base.env.random_theta and not base.env.random_direction
    assert (base.initial.x, base.initial.y) == (0.0, 0.0)
    rnd = gym.make("ViscotaxisRandomGradient-v0").unwrapped.scene
    assert rnd.env.random_direction and rnd.flagellum.beads == base.flagellum.beads
    paper = gym.make("ViscotaxisPaper-v0").unwrapped.scene
    assert (paper.field.kind, paper.field.alpha, paper.flagellum.beads) == ("comoving", 0.4, 50)
    assert paper.integrator.kind == "implicit"


def test_keyword_overrides():
    env = gym.make("Viscotaxis-v0", c0_max=0.2, sensing_noise=0.1, beads=12, max_beats=7,
                   overrides={"field.alpha": 0.2}).unwrapped
    sc = env.scene
    assert (sc.env.c0_max, sc.env.sensing_noise, sc.env.max_beats) == (0.2, 0.1, 7)
    assert (sc.flagellum.beads, sc.field.alpha) == (12, 0.2)
    assert env.swimmers.pos.shape == (1, 12, 2)
    assert gym.make("Viscotaxis-v0", overrides=["field.alpha=0.3"]).unwrapped.scene.field.alpha == 0.3
    with pytest.raises(TypeError, match="unknown environment argument"):
        gym.make("Viscotaxis-v0", c0max=0.2)
    with pytest.raises(SceneError, match="c0_max"):
        gym.make("Viscotaxis-v0", c0_max=-1.0)


# ---------------------------------------------------------------------------------- checkers
@pytest.mark.parametrize("env_id", IDS)
def test_gymnasium_check_env_without_warnings(env_id):
    from gymnasium.utils.env_checker import check_env

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = gym.make(env_id, **FAST)
        check_env(env.unwrapped)           # includes the rgb_array render check through env.spec
        env.close()


@pytest.mark.parametrize("env_id", IDS)
def test_sb3_check_env_without_warnings(env_id):
    from stable_baselines3.common.env_checker import check_env

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(gym.make(env_id, **FAST), warn=True)
        check_env(gym.make(env_id, **FAST).unwrapped, warn=True)


# ------------------------------------------------------------------------------------ seeding
@pytest.mark.parametrize("env_id,kwargs", [("Viscotaxis-v0", {}),
                                           ("ViscotaxisRandomGradient-v0", {"sensing_noise": 0.2})])
def test_same_seed_same_episode_bit_for_bit(env_id, kwargs):
    actions = _actions(8)
    runs = []
    for _ in range(2):
        env = gym.make(env_id, **FAST, **kwargs)
        obs, info = env.reset(seed=7)
        trace = [(obs, info)]
        for a in actions:
            trace.append(env.step(a))
        obs, info = env.reset()            # the second episode continues the generator
        trace.append((obs, info))
        runs.append(trace)
    for x, y in zip(*runs):
        for u, v in zip(x, y):
            if isinstance(u, dict):
                assert u.keys() == v.keys()
                for k in u:
                    assert np.array_equal(u[k], v[k]), k
            else:
                assert np.array_equal(u, v)
    other = gym.make(env_id, **FAST, **kwargs).reset(seed=8)[0]
    assert not np.array_equal(other, runs[0][0][0])


def test_start_angle_and_direction_are_drawn_from_the_seeded_generator():
    env = gym.make("ViscotaxisRandomGradient-v0").unwrapped
    thetas, dirs = [], []
    for seed in range(40):
        env.reset(seed=seed)
        thetas.append(env.engine.start_theta[0])
        dirs.append(env.engine.direction[0])
        rng = np.random.default_rng(seed)
        assert env.engine.start_theta[0] == rng.uniform(-math.pi, math.pi)
        assert env.engine.direction[0] == rng.uniform(-math.pi, math.pi)
    assert min(thetas) >= -math.pi and max(thetas) < math.pi and np.std(thetas) > 1.0
    assert np.std(dirs) > 1.0
    fixed = gym.make("Viscotaxis-v0").unwrapped
    fixed.reset(seed=1)
    assert fixed.engine.direction[0] == pytest.approx(math.pi / 2)


# ------------------------------------------------------------------------------ reset options
def test_reset_options_set_the_start_exactly():
    env = gym.make("Viscotaxis-v0").unwrapped
    theta0, xy = 1.234, (0.5, -2.0)
    obs, info = env.reset(seed=0, options={"theta": theta0, "position": xy})
    # the same straight rod, one beat at C0 = 0, through the physics API directly
    sw = Swimmers(env.scene, batch=1)
    sw.reset(np.array([theta0]), np.array([xy]))
    spb = env.scene.run.samples_per_beat
    s = sw.advance(1, spb, raise_on_divergence=False)
    assert np.array_equal(info["com"], s.com[0, -1])
    assert info["theta"] == pytest.approx(analysis.beat_average(s.theta, spb)[0, 0], abs=1e-13)
    assert obs[0] == np.float32(math.cos(info["theta"])) and obs[1] == np.float32(math.sin(info["theta"]))
    assert env.engine.start_theta[0] == theta0 and tuple(env.engine.start_com[0]) == xy
    assert info["beat"] == 0
    assert info["eta"] == pytest.approx(viscosity_at(2, sw.fpar[0], *s.com[0, -1]), rel=1e-14)
    # the direction option of the random-gradient variant
    rnd = gym.make("ViscotaxisRandomGradient-v0").unwrapped
    _, info = rnd.reset(seed=0, options={"direction": 0.3})
    assert info["direction"] == 0.3
    assert rnd.swimmers.fpar[0, 1] == math.cos(0.3) and rnd.swimmers.fpar[0, 2] == math.sin(0.3)
    with pytest.raises(ValueError, match="unknown"):
        env.reset(options={"angle": 1.0})


# --------------------------------------------------------------------------- rewards and ends
def test_rewards_telescope_to_log_eta_and_target_terminates():
    env = gym.make("Viscotaxis-v0", target_eta=1.2).unwrapped
    _, info = env.reset(seed=0, options={"theta": math.pi / 2})      # straight up the gradient
    eta0, total = info["eta"], 0.0
    for beat in range(1, 50):
        obs, r, te, tr, info = env.step(np.zeros(1, np.float32))
        total += r
        assert info["beat"] == beat and not tr
        assert obs[2] == np.float32(math.log(info["eta"]))
        if te:
            break
    assert te and info["eta"] >= 1.2
    assert total == pytest.approx(math.log(info["eta"] / eta0), abs=1e-12)


def test_truncation_after_max_beats():
    env = gym.make("Viscotaxis-v0", max_beats=3)
    env.reset(seed=0)
    flags = [env.step(np.zeros(1, np.float32))[3] for _ in range(3)]
    assert flags == [False, False, True]


def test_paper_scene_senses_eta0_at_the_centre():
    env = gym.make("ViscotaxisPaper-v0", max_beats=2)
    obs, info = env.reset(seed=0)
    obs2, r, *_ = env.step(np.ones(1, np.float32))
    assert obs[2] == 0.0 and obs2[2] == 0.0 and r == 0.0 and info["eta"] == 1.0


def test_log_viscosity_matches_the_kernel_field():
    rng = np.random.default_rng(0)
    xy = rng.normal(scale=5.0, size=(20, 2))
    for kind in range(4):
        fpar = np.tile([0.4, math.cos(0.7), math.sin(0.7), 0.05], (20, 1))
        got = log_viscosity(kind, fpar, xy)
        want = [math.log(viscosity_at(kind, fpar[i], xy[i, 0], xy[i, 1])) for i in range(20)]
        np.testing.assert_allclose(got, want, rtol=1e-13, atol=1e-13)


def test_sensing_noise_is_log_normal_and_reward_uses_true_eta():
    env = gym.make("Viscotaxis-v0", sensing_noise=0.5, max_beats=50)
    _, info = env.reset(seed=3)
    residuals = []
    for _ in range(30):
        obs, r, te, tr, info = env.step(np.zeros(1, np.float32))
        residuals.append(obs[2] - math.log(info["eta"]))
    assert 0.3 < np.std(residuals) < 0.7
    assert np.all(np.abs(residuals) < LOG_ETA_BOUND)


# ------------------------------------------------------------------------------ vector env
def test_make_vec_gives_the_native_env_with_next_step_autoreset():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        venv = gym.make_vec("Viscotaxis-v0", num_envs=5, **FAST)
    assert isinstance(venv, ViscotaxisVectorEnv)
    assert venv.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP
    assert venv.observation_space.shape == (5, 3) and venv.action_space.shape == (5, 1)
    venv.reset(seed=0)
    calls = venv.batch.physics_calls
    for _ in range(3):
        venv.step(np.zeros((5, 1), np.float32))
    assert venv.batch.physics_calls == calls + 3      # one compiled advance per step, for all swimmers


@pytest.mark.parametrize("env_id,kwargs", [("Viscotaxis-v0", {}),
                                           ("ViscotaxisRandomGradient-v0", {"sensing_noise": 0.1})])
def test_vector_env_reproduces_the_single_envs(env_id, kwargs):
    """Env i of make_vec(...).reset(seed=s) is make(id).reset(seed=s + i), across autoresets."""
    num, seed, steps = 3, 11, 10
    kwargs = {"max_beats": 4, **kwargs}
    venv = gym.make_vec(env_id, num_envs=num, **kwargs)
    actions = _actions(steps, num)
    obs, _ = venv.reset(seed=seed)
    vec = [(obs, np.zeros(num), np.zeros(num, bool), np.zeros(num, bool))]
    for a in actions:
        obs, r, te, tr, _ = venv.step(a)
        vec.append((obs, r, te, tr))
    for i in range(num):
        single = _run_single(gym.make(env_id, **kwargs), seed + i, actions[:, i])
        for t, (o, r, te, tr) in enumerate(single):
            assert np.array_equal(o, vec[t][0][i]), (i, t)
            assert r == vec[t][1][i] and te == vec[t][2][i] and tr == vec[t][3][i], (i, t)


def test_vector_autoreset_step_returns_the_reset_observation():
    venv = gym.make_vec("Viscotaxis-v0", num_envs=2, max_beats=2)
    venv.reset(seed=0)
    zero = np.zeros((2, 1), np.float32)
    venv.step(zero)
    _, _, _, tr, info = venv.step(zero)
    assert tr.all() and (info["beat"] == 2).all()
    obs, r, te, tr, info = venv.step(zero)
    assert not tr.any() and not te.any() and (r == 0).all() and (info["beat"] == 0).all()
    assert info["_com"].all() and np.isfinite(obs).all()


def test_vector_reset_options_per_env_and_reset_mask():
    venv = gym.make_vec("Viscotaxis-v0", num_envs=3)
    thetas = np.array([0.1, 0.2, 0.3])
    venv.reset(seed=0, options={"theta": thetas, "position": (1.0, 2.0)})
    assert np.array_equal(venv.batch.start_theta, thetas)
    assert np.array_equal(venv.batch.start_com, np.tile([1.0, 2.0], (3, 1)))
    venv.step(np.zeros((3, 1), np.float32))
    before = venv.batch.sw.pos.copy()
    _, info = venv.reset(options={"reset_mask": np.array([False, True, False]), "theta": 2.0})
    assert np.array_equal(venv.batch.sw.pos[[0, 2]], before[[0, 2]])    # the others did not move
    assert venv.batch.start_theta[1] == 2.0 and info["beat"][1] == 0 and info["beat"][0] == 1


# --------------------------------------------------------------------------------- SB3 adapter
def test_sb3_adapter_semantics_match_the_single_env():
    from viscogym.envs.sb3_adapter import SB3VecEnv

    num = 2
    adapter = SB3VecEnv("Viscotaxis-v0", num_envs=num, max_beats=3)
    adapter.seed(5)
    obs = adapter.reset()
    actions = _actions(4, num)
    steps = [adapter.step(a) for a in actions]
    for i in range(num):
        env = gym.make("Viscotaxis-v0", max_beats=3)
        o, _ = env.reset(seed=5 + i)
        assert np.array_equal(o, obs[i])
        for t in range(3):
            o, r, te, tr, _ = env.step(actions[t, i])
            assert r == pytest.approx(steps[t][1][i], rel=1e-6) and steps[t][2][i] == (te or tr)
        sb3_obs, _, dones, infos = steps[2]
        assert dones[i] and infos[i]["TimeLimit.truncated"]
        assert np.array_equal(infos[i]["terminal_observation"], o)
        o, _ = env.reset()                 # SB3 resets in the same step
        assert np.array_equal(sb3_obs[i], o)
        o, *_ = env.step(actions[3, i])
        assert np.array_equal(steps[3][0][i], o)


def test_ppo_trains_on_the_native_batch():
    from stable_baselines3 import PPO

    from viscogym.envs.sb3_adapter import SB3VecEnv

    adapter = SB3VecEnv("Viscotaxis-v0", num_envs=4, max_beats=10)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        model = PPO("MlpPolicy", adapter, n_steps=16, batch_size=16, seed=0)
        model.learn(64)
    assert model.num_timesteps >= 64


# ---------------------------------------------------------------------------------- rendering
def test_render_frame_and_video(tmp_path):
    from gymnasium.wrappers import RecordVideo

    env = gym.make("Viscotaxis-v0", render_mode="rgb_array", max_beats=5)
    env.reset(seed=0)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.shape == (400, 400, 3)
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 10     # field, contours, trail, flagellum
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        rec = RecordVideo(env, str(tmp_path / "videos"), episode_trigger=lambda e: True, disable_logger=True)
        rec.reset(seed=0)
        done = False
        while not done:
            *_, te, tr, _ = rec.step(np.array([0.5], np.float32))
            done = te or tr
        rec.close()
    videos = list((tmp_path / "videos").glob("*.mp4"))
    assert len(videos) == 1 and videos[0].stat().st_size > 1000
    import imageio

    with imageio.get_reader(str(videos[0])) as reader:
        frames = [f for f in reader]
    assert len(frames) == 6 and frames[0].shape == (400, 400, 3)       # the reset frame + 5 beats
    venv = gym.make_vec("Viscotaxis-v0", num_envs=2, render_mode="rgb_array")
    venv.reset(seed=0)
    frames = venv.render()
    assert len(frames) == 2 and frames[0].shape == (400, 400, 3)


# --------------------------------------------------------------------------------- divergence
def test_divergence_truncates_with_a_reason_and_finite_observations():
    env = gym.make("Viscotaxis-v0")
    obs0, _ = env.reset(seed=0)
    env.unwrapped.swimmers.pos[0, 3] = np.nan                  # corrupt the state
    for _ in range(2):                                         # stepping on stays finite
        obs, r, te, tr, info = env.step(np.zeros(1, np.float32))
        assert tr and not te and r == 0.0 and info["diverged"]
        assert "Newton" in info["reason"] or "non-finite" in info["reason"]
        assert np.isfinite(obs).all() and np.array_equal(obs, obs0) and np.isfinite(info["com"]).all()
    obs, info = env.reset()
    assert not info["diverged"] and np.isfinite(obs).all()


def test_divergence_in_the_vector_env_ends_only_that_episode():
    venv = gym.make_vec("Viscotaxis-v0", num_envs=3)
    venv.reset(seed=0)
    venv.batch.sw.pos[1, 2] = np.inf
    obs, r, te, tr, info = venv.step(np.zeros((3, 1), np.float32))
    assert tr.tolist() == [False, True, False] and np.isfinite(obs).all() and np.isfinite(r).all()
    assert info["_reason"].tolist() == [False, True, False] and isinstance(info["reason"][1], str)
    obs, r, te, tr, info = venv.step(np.zeros((3, 1), np.float32))   # autoreset of env 1
    assert not tr.any() and info["beat"].tolist() == [2, 0, 2] and "reason" not in info


def test_failed_warm_up_beat_ends_the_episode_at_the_first_step():
    env = gym.make("Viscotaxis-v0").unwrapped
    batch, idx = env.engine, env._idx
    env.reset(seed=0)
    batch.begin_reset(idx, [{"theta": 0.5}])
    batch.sw.pos[0, 4] = np.nan
    batch.finish_reset(idx, batch.advance())
    info = batch.info(0)
    assert info["diverged"] and info["reason"].startswith("warm-up beat")
    assert np.isfinite(batch.obs).all() and batch.obs[0, 0] == np.float32(math.cos(0.5))
    obs, r, te, tr, info = env.step(np.zeros(1, np.float32))
    assert tr and info["reason"].startswith("warm-up beat") and np.isfinite(obs).all()


# ---------------------------------------------------------------------------- passive benchmark
def test_passive_benchmark_reproduces_the_paper(tmp_path, capsys):
    from viscogym.envs.passive import PAPER_OMEGA1, main_passive, run_passive

    result = run_passive(angles=4, alphas=(0.4,), beats=8)
    assert result["beads"] == 50
    assert abs(result["omega1"] / PAPER_OMEGA1 - 1) < 0.03, result["omega1"]
    assert all(r["omega"] * math.cos(r["theta_mid"]) > 0 for r in result["rows"])   # positive viscotaxis
    plot = tmp_path / "passive.png"
    assert main_passive(["--angles", "4", "--alphas", "0.4", "--beats", "5", "--plot", str(plot)]) in (0, 1)
    assert plot.stat().st_size > 10_000
    assert "Omega1 tau" in capsys.readouterr().out


def test_env_bench_smoke(capsys):
    from viscogym.bench.envs import main_env_bench

    assert main_env_bench(["--episodes", "64", "--beats", "2", "--beads", "8"]) == 0
    out = capsys.readouterr().out
    for label in ("single env", "SyncVectorEnv x16", "native vector x16", "native vector x64", "overhead"):
        assert label in out
