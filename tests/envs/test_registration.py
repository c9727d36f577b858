"""Registration of the ids (scene files, entry points, keyword arguments) and the Gymnasium and
SB3 API checkers."""
import math
import warnings

import gymnasium as gym
import numpy as np
import pytest

from tests.envs.common import FAST, IDS
from viscogym.envs.env import ViscotaxisEnv
from viscogym.registration import ENVIRONMENTS
from viscogym.simulation.scene import SceneError, load_scene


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
    assert (base.field.kind, base.field.alpha) == ("exponential", 0.4)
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


# --------------------------------------------------------------------------- episode length
CHEAP = {"beads": 8, "steps_per_beat": 32}    # the episode length does not depend on the physics


def _first_truncation(env, limit):
    env.reset(seed=0)
    for beat in range(1, limit + 1):
        *_, te, tr, info = env.step(np.zeros(1, np.float32))
        assert not te
        if tr:
            return beat, info
    return None, info


@pytest.mark.parametrize("env_id", IDS)
def test_spec_max_episode_steps_is_where_the_env_truncates(env_id):
    """gym.spec(id).max_episode_steps is the scene's max_beats, the step at which the environment
    truncates by itself, and gym.make's TimeLimit (from the spec) ends the episode at that same step."""
    spec = gym.spec(env_id)
    max_beats = load_scene(ENVIRONMENTS[env_id]).env.max_beats
    assert spec.max_episode_steps == max_beats == (300 if env_id == "ViscotaxisLandscape-v0" else 200)
    env = gym.make(env_id, **CHEAP)
    assert env.unwrapped.engine.max_beats == spec.max_episode_steps
    beat, info = _first_truncation(env.unwrapped, max_beats + 1)          # the env alone, no TimeLimit
    assert beat == spec.max_episode_steps and info["beat"] == beat and not info["diverged"]
    assert _first_truncation(env, max_beats + 1)[0] == spec.max_episode_steps      # through gym.make
    venv = gym.make_vec(env_id, num_envs=1, **CHEAP)                        # make_vec passes it on
    assert venv.engine.max_beats == spec.max_episode_steps


@pytest.mark.bad_input(
    '`max_beats` above the registered `max_episode_steps`',
    '`gym.make(id, max_beats=K)`',
    "a warning: pass `max_episode_steps=K` too, or gym.make's TimeLimit ends the episode at the "
    'registered limit',
    section='scenes')
def test_max_beats_sets_the_episode_length_beyond_the_spec_limit():
    """Episodes longer than the spec's max_episode_steps, as documented: max_beats=K together with
    max_episode_steps=K for gym.make's TimeLimit (max_beats alone warns that the TimeLimit ends
    the episode first); the vector env takes max_beats alone."""
    longer = gym.spec("Viscotaxis-v0").max_episode_steps + 3
    with pytest.warns(UserWarning, match=f"max_episode_steps={longer}"):
        gym.make("Viscotaxis-v0", max_beats=longer, **CHEAP)
    beat, _ = _first_truncation(gym.make("Viscotaxis-v0", max_beats=longer, max_episode_steps=longer, **CHEAP),
                                longer + 1)
    venv = gym.make_vec("Viscotaxis-v0", num_envs=1, max_beats=longer, **CHEAP)
    assert venv.engine.max_beats == longer
    assert beat == longer


def test_registration_data_matches_the_scene_files():
    """The ids are registered from data (no scene file read at import): each id's episode limit is
    its scene file's env.max_beats."""
    from viscogym.registration import MAX_EPISODE_STEPS

    assert set(MAX_EPISODE_STEPS) == set(ENVIRONMENTS)
    for env_id, scene in ENVIRONMENTS.items():
        assert MAX_EPISODE_STEPS[env_id] == load_scene(scene).env.max_beats == gym.spec(env_id).max_episode_steps


def test_importing_a_lower_layer_loads_no_higher_one():
    """A fresh interpreter importing the physics loads only the package root's registration (gymnasium)
    and the physics: no simulation, analysis, envs or scene file."""
    import subprocess
    import sys

    code = ("import sys, viscogym.physics.forces; "
            "print(' '.join(sorted(m for m in sys.modules if m.startswith('viscogym'))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert {m.split(".")[1] for m in out if "." in m} <= {"physics", "registration", "utils"}, out
