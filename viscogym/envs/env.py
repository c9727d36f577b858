"""Gymnasium environment of one beating flagellum steering by its mean spontaneous curvature."""
from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from viscogym.envs.engine import (EpisodeEngine, action_space, build_scene, check_render, check_seed,
                                  option_rows)
from viscogym.envs.observations import observation_space
from viscogym.envs.render import RENDER_FPS, Renderer
from viscogym.simulation import Scene, Swimmers, load_scene

class ViscotaxisEnv(gym.Env):
    r"""A beating flagellum that steers through a viscosity gradient by its mean curvature.

    ## Description

    A bead-spring flagellum of length L (N beads, resistive-force-theory drag, the model of Anand,
    Elgeti and Gompper, "Viscotaxis of beating flagella at surfaces") beats with period tau and
    swims with its head (bead 0) ahead. In a viscosity gradient a symmetric beat turns it towards
    higher viscosity (positive viscotaxis, Omega = Omega1 alpha cos theta). The agent sets the
    mean spontaneous curvature C0 of the beat, which adds a rotation of its own, and is rewarded
    for the viscosity it climbs. One step is one beat. The scene file (``envs/<scene>.toml``)
    defines the flagellum, the field, the integrator and the ``[env]`` keys below.

    | id                            | scene                        | field                                              |
    |-------------------------------|------------------------------|----------------------------------------------------|
    | `Viscotaxis-v0`               | `viscotaxis`                 | exponential, ln(eta / eta0) = 0.4 y/L; bottom 0.05 |
    | `ViscotaxisRandomGradient-v0` | `viscotaxis-random-gradient` | the same along a direction drawn per episode       |
    | `ViscotaxisPaper-v0`          | `viscotaxis-paper`           | the paper's comoving gradient, alpha = 0.4, N = 50 |
    | `ViscotaxisNoisy-v0`          | `viscotaxis-noisy`           | as Viscotaxis-v0, rotational noise at Pe = 2       |
    | `ViscotaxisEgocentric-v0`     | `viscotaxis-egocentric`      | random direction; egocentric observation (no angle)|
    | `ViscotaxisLandscape-v0`      | `viscotaxis-landscape`       | a random landscape of patches per episode, 300 beats|

    ## Action Space

    `Box(-1, 1, (1,), float32)`: the mean spontaneous curvature C0 L = `c0_max` * clip(action, -1, 1),
    held for the whole beat. C0 < 0 turns the swimmer anticlockwise.

    | Num | Action                              | Min | Max | Type    | Unit              |
    |-----|-------------------------------------|-----|-----|---------|-------------------|
    | 0   | mean spontaneous curvature C0 / c0_max | -1 | 1   | float32 | (C0 L = c0_max a) |

    ## Observation Space

    `Box(float32)` of shape `(3,)`:

    | Num | Observation                                   | Min  | Max | Type    | Unit       |
    |-----|-----------------------------------------------|------|-----|---------|------------|
    | 0   | cos theta                                     | -1   | 1   | float32 |            |
    | 1   | sin theta                                     | -1   | 1   | float32 |            |
    | 2   | ln(eta(r_cm) / eta0), with optional noise     | -20  | 20  | float32 | (ln eta0)  |

    theta is the polarity angle (from bead N-1 to bead 0, anticlockwise from +x) averaged over the
    beat just finished; r_cm is the centre of mass at the end of that beat. With
    `sensing_noise` = sigma > 0 the observed eta is multiplied by exp(sigma xi), xi standard
    normal from the environment's generator (log-normal noise); reward and termination use the
    true eta. In the comoving field of `ViscotaxisPaper-v0`, eta at the centre is eta0 by
    definition, so component 2 is 0 (plus noise).

    ## Rewards

    ln eta(r_cm) at the end of the beat minus ln eta(r_cm) at its start: the episode return is
    ln(eta_final / eta_start). It is 0 in the comoving field (the paper scene is a benchmark).
    In a landscape with `top_region` set, the beat that first ends in the top region also earns
    `top_bonus` (1) and terminates the episode.

    ## Starting State

    A straight rod with its centre at (`initial.x`, `initial.y`) (y0 = 0: eta = eta0) and
    polarity angle theta uniform in [-pi, pi) (`random_theta`; else `initial.theta`); with
    `random_direction` the gradient direction is uniform in [-pi, pi). Both come from the
    environment's generator (seeded by `reset(seed=...)`). `reset(options={"theta": ...,
    "position": (x, y), "direction": ...})` sets the start exactly. The straight rod is not a
    beating shape, so `reset` runs one warm-up beat with C0 = 0 (not counted in `beat`); the
    first observation is the average over that beat.

    ## Episode End

    1. Termination: `target_eta` is set and eta(r_cm) >= `target_eta`; or `min_eta` is set and
       eta(r_cm) <= `min_eta` (the bottom of the gradient tasks, 0.05: y = -7.5 L along the
       gradient); or (landscapes) ln eta(r_cm) is in the top region: within `top_region` of the
       landscape's ln eta range below its highest node. A landscape episode starts at least 4 L
       from every grid node of its top region.
    2. Truncation: `max_beats` beats (200 by default) have been stepped. The registered spec
       carries the same number as `max_episode_steps` (so tools that read the spec see it, and the
       TimeLimit of `gym.make` coincides with it). Shorter episodes: `max_beats=K`; longer ones:
       `gym.make(id, max_beats=K, max_episode_steps=K)` (the TimeLimit would end them at 200).
    3. Truncation: the simulation failed (Newton failure, torn bond, non-finite numbers). The
       observation is then the last valid one, the reward 0, and `info["diverged"]` is True with
       the cause in `info["reason"]`. No observation is ever NaN.

    ## Information

    `info` holds `com` (centre of mass at the end of the beat, L), `theta` (beat-averaged,
    unwrapped, rad), `eta` (true eta(r_cm) / eta0), `beat` (steps since reset), `direction`
    (gradient direction, rad from +x), `substeps` (backward-Euler substeps the implicit integrator
    took in this beat where a full step did not converge: a hint to raise `steps_per_beat`; the
    integrator's SubdividedStepWarning is not emitted by the environments), `diverged` (bool)
    and, when diverged, `reason`.

    ## Arguments

    ```python
    import gymnasium as gym
    import viscogym
    env = gym.make("Viscotaxis-v0", c0_max=0.2, sensing_noise=0.1, overrides={"field.alpha": 0.2})
    ```

    | Argument          | Default        | Description                                                       |
    |-------------------|----------------|-------------------------------------------------------------------|
    | `scene`           | (per id)       | shipped scene name, path to a scene TOML, or a `Scene`            |
    | `overrides`       | None           | `{"section.key": value}` or `["section.key=value"]` scene overrides |
    | `render_mode`     | None           | None or `"rgb_array"`                                             |
    | `render_size`     | 400            | frame width = height in pixels (even)                             |
    | `c0_max`          | 0.3            | C0 L at action +1 (`env.c0_max`)                                  |
    | `max_beats`       | 200            | truncation (`env.max_beats`)                                      |
    | `target_eta`      | None           | eta / eta0 that terminates (`env.target_eta`)                     |
    | `min_eta`         | None (**)      | eta / eta0 at or below which the episode terminates (`env.min_eta`) |
    | `random_theta`    | True           | random start angle (`env.random_theta`)                           |
    | `random_direction`| False (*)      | random gradient direction (`env.random_direction`)                |
    | `sensing_noise`   | 0              | sigma of the log-normal noise on the observed eta                 |
    | `observation`     | compass        | "compass" or "egocentric" (`env.observation`)                     |
    | `random_landscape`| False          | a new grid landscape per episode (`env.random_landscape`)         |
    | `top_region`      | None           | landscape: top fraction of the ln eta range that ends the episode |
    | `top_bonus`       | 1.0            | reward on reaching the top region (`env.top_bonus`)               |
    | `beads`           | (scene)        | N (`flagellum.beads`)                                             |
    | `alpha`           | (scene)        | field gradient (`field.alpha`)                                    |
    | `steps_per_beat`  | (integrator)   | time steps per beat (`integrator.steps_per_beat`)                 |
    | `model`           | "bead-chain"   | "bead-chain" or "spp", the calibrated orientation model (`model.kind`) |

    (*) True for `ViscotaxisRandomGradient-v0`. (**) 0.05 in the four gradient tasks. The keyword
    shortcuts win over `overrides`.
    `flagellum.c0` of the scene is not used: C0 comes from the action.

    ## Vector environment

    `gym.make_vec(id, num_envs=n)` returns the native :class:`viscogym.envs.vector_env.ViscotaxisVectorEnv`,
    which steps all n swimmers in one compiled call; `reset(seed=s)` seeds env i with s + i, so
    env i reproduces `gym.make(id).reset(seed=s + i)` bit for bit.

    ## Ids in subprocesses

    A process that never ran `import viscogym` (SB3 `SubprocVecEnv`, gymnasium `AsyncVectorEnv`,
    RLlib env runners) needs the id with its module, `"viscogym:Viscotaxis-v0"`.

    ## Version History

    - v0, package 0.2.0 (2026-12-25): study-grade defaults. The implicit integrator runs BDF3 at
      96 steps per beat (Omega1 within 0.01 % of converged at a constant C0, BDF2 at 128 steps was
      +0.50 %; under an agent's changing C0 as close as BDF2 at 128), and the first 2 steps after a
      reset are resolved by finer steps (the start from rest was first-order accurate).
      The gradient tasks' field is exponential, ln(eta / eta0) = 0.4 (r . d) / L (the same relative
      gradient everywhere, no floor and no dead zone), and an episode terminates at the bottom,
      eta <= 0.05 eta0. The landscape repeats periodically (no flat ground beyond an edge) and an
      episode starts at least 4 L from its top region. Results of 0.1.0 (BDF2, the linear field
      eta = max(0.05, 1 + 0.4 y / L), a clamped landscape) are not comparable with these.
    - v0, package 0.1.0: initial release (the bead chain of the paper, implicit overdamped BDF2).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": RENDER_FPS}

    def __init__(self, scene: str | Scene = "viscotaxis", render_mode: str | None = None,
                 overrides=None, render_size: int = 400, **kwargs):
        check_render(render_mode, render_size, self.metadata["render_modes"])
        self.scene = build_scene(scene, overrides, **kwargs)
        registered = load_scene(scene).env.max_beats if isinstance(scene, str) else None
        if registered is not None and self.scene.env.max_beats > registered:
            gym.logger.warn(f"max_beats = {self.scene.env.max_beats} is above the registered max_episode_steps = "
                            f"{registered}: the TimeLimit of gym.make ends episodes there first; pass "
                            f"max_episode_steps={self.scene.env.max_beats} to gym.make as well")
        self.render_mode = render_mode
        self.action_space = action_space()
        self.observation_space = observation_space(self.scene.env.observation)
        self.engine = EpisodeEngine(self.scene, 1, keep_trails=render_mode is not None)
        self._renderer = Renderer.for_scene(self.scene, render_size) if render_mode is not None else None
        self._idx = np.zeros(1, dtype=np.intp)

    @property
    def swimmers(self) -> Swimmers:
        """The physics state (a batch of one)."""
        return self.engine.swimmers

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        seed = check_seed(seed)        # numpy integers seed as the vector env's do
        super().reset(seed=seed)
        engine = self.engine
        engine.rngs[0] = self.np_random
        engine.reset(self._idx, option_rows(options, 1))
        return engine.obs[0].copy(), engine.info(0)

    def step(self, action):
        engine = self.engine
        engine.require_seeded("ViscotaxisEnv")
        reward, terminated, truncated = engine.step(self._idx, action)
        return engine.obs[0].copy(), float(reward[0]), bool(terminated[0]), bool(truncated[0]), engine.info(0)

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("ViscotaxisEnv.render() called without a render_mode; "
                            "create the env with render_mode='rgb_array'")
            return None
        return self.engine.frame(self._renderer, 0)
