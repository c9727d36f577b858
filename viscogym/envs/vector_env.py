"""Native Gymnasium vector environment: all swimmers of a batch in one compiled call per step.

``gym.make_vec("Viscotaxis-v0", num_envs=64)`` returns :class:`ViscotaxisVectorEnv` (through the
``vector_entry_point`` of the registration). Semantics are those of
:class:`viscogym.envs.env.ViscotaxisEnv`, per sub-environment, with gymnasium 1.x next-step autoreset.
"""
from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from viscogym.envs.engine import (EpisodeEngine, action_space, build_scene, check_count, check_render, check_seed,
                                  option_rows, real_actions)
from viscogym.envs.observations import observation_space
from viscogym.envs.render import RENDER_FPS, Renderer
from viscogym.simulation.scene import Scene, SceneError, beat_work_error, one_line

MAX_NUM_ENVS = 1_000_000
"""Most sub-environments (the beat work limit of the scene usually binds first)."""


class ViscotaxisVectorEnv(VectorEnv):
    """``num_envs`` independent Viscotaxis episodes stepped in one ``Swimmers.advance`` call per step.

    - Seeding: ``reset(seed=s)`` seeds sub-environment i with ``s + i`` (the convention of
      gymnasium's SyncVectorEnv); a list seeds each one explicitly; ``None`` keeps the running
      generators. Sub-environment i then reproduces ``gym.make(id).reset(seed=s + i)`` followed by
      the same actions bit for bit, including later episodes (each sub-environment's generator
      runs on across its autoresets as a single env's does across unseeded resets).
    - Autoreset (``metadata["autoreset_mode"]`` = NEXT_STEP): the step after a sub-environment
      terminated or truncated resets it instead of applying its action, and returns its reset
      observation with reward 0 and terminated = truncated = False. The warm-up beat of that reset
      (see :class:`~viscogym.envs.env.ViscotaxisEnv`) runs in the same compiled call as the other
      sub-environments' beats.
    - ``reset(options=...)``: ``theta``, ``position`` and ``direction`` as for the single env,
      each a scalar (all sub-environments) or one value per sub-environment; ``reset_mask``
      (bool array) resets only those sub-environments.
    - infos: gymnasium's vector layout, ``info[key]`` an array over sub-environments and
      ``info["_" + key]`` its mask; ``reason`` is present only where a simulation failed.
    - ``physics_seconds``: wall time spent in ``Swimmers.advance`` (for the Python overhead).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": RENDER_FPS,
                "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 1, scene: str | Scene = "viscotaxis", render_mode: str | None = None,
                 overrides=None, render_size: int = 400, max_episode_steps: int | None = None, **kwargs):
        num_envs = check_count(num_envs, "num_envs", 1, MAX_NUM_ENVS)
        check_render(render_mode, render_size, self.metadata["render_modes"])
        if max_episode_steps is not None:
            # gym.make_vec passes the spec's number (the scene's env.max_beats) unasked: max_beats wins over
            # that one; a different max_episode_steps the user gave beside a different max_beats is refused
            given = kwargs.get("max_beats", max_episode_steps)
            if given != max_episode_steps and max_episode_steps != build_scene(scene, overrides).env.max_beats:
                raise ValueError(f"max_episode_steps = {max_episode_steps!r} and max_beats = {given!r}: "
                                 "two names of the episode length; give one of them (or the same number)")
            kwargs.setdefault("max_beats", max_episode_steps)
        self.scene = build_scene(scene, overrides, **kwargs)
        error = beat_work_error(self.scene, num_envs)
        if error:
            raise SceneError(f"num_envs = {num_envs}: {error}")
        self.num_envs = num_envs
        self.render_mode = render_mode
        self.single_action_space = action_space()
        self.single_observation_space = observation_space(self.scene.env.observation)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.engine = EpisodeEngine(self.scene, num_envs, keep_trails=render_mode is not None)
        self._renderer = Renderer.for_scene(self.scene, render_size) if render_mode is not None else None
        self._all = np.arange(num_envs)
        self._autoreset = np.zeros(num_envs, dtype=bool)

    @property
    def physics_seconds(self) -> float:
        return self.engine.physics_seconds

    def reset(self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None):
        n = self.num_envs
        if isinstance(seed, (list, tuple, np.ndarray)):
            seeds = [check_seed(s, f"seed[{i}]") for i, s in enumerate(seed)]
            if len(seeds) != n:
                raise ValueError(f"seed: {len(seeds)} seeds for num_envs = {n}")
            seed = None
        else:
            seed = check_seed(seed)
            seeds = [None if seed is None else seed + i for i in range(n)]
        super().reset(seed=seed)
        if options is not None and not isinstance(options, dict):
            raise ValueError(f"reset options = {one_line(options)}: expected a dict")
        options = dict(options or {})
        mask = options.pop("reset_mask", None)
        if mask is None:
            mask = np.ones(n, dtype=bool)
        else:
            mask = np.asarray(mask)
            if mask.shape != (n,) or mask.dtype != np.bool_ or not mask.any():
                raise ValueError(f"options['reset_mask'] must be a bool array of shape ({n},) with a True value")
        idx = np.flatnonzero(mask)
        rows = option_rows(options, n)
        engine = self.engine
        for i in idx:
            engine.seed(int(i), seeds[i])
        engine.reset(idx, [rows[i] for i in idx])
        self._autoreset[idx] = False
        return engine.obs.copy(), engine.infos()

    def step(self, actions):
        engine = self.engine
        engine.require_seeded("ViscotaxisVectorEnv")
        actions = real_actions(actions, self.num_envs)
        stepping = ~self._autoreset
        rewards, terminated, truncated = engine.step(self._all[stepping], actions[stepping],
                                                     reset_idx=self._all[self._autoreset])
        self._autoreset = terminated | truncated
        return engine.obs.copy(), rewards, terminated, truncated, engine.infos()

    def render(self):
        if self.render_mode is None:
            return None
        return tuple(self.engine.frame(self._renderer, i) for i in range(self.num_envs))
