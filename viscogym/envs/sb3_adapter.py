"""A stable-baselines3 ``VecEnv`` over the native vector environment, so PPO trains on the batch.

    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecMonitor
    from viscogym.envs.sb3_adapter import SB3VecEnv

    venv = VecMonitor(SB3VecEnv("Viscotaxis-v0", num_envs=64))   # VecMonitor: episode statistics
    PPO("MlpPolicy", venv).learn(100_000)

SB3 semantics: ``step`` returns (obs, rewards, dones, infos) with dones = terminated or truncated;
a finished sub-environment is reset in the same step (SB3's auto-reset), its returned
observation is the first of the new episode and its info carries ``terminal_observation`` (the
last observation of the finished episode) and ``TimeLimit.truncated`` (truncated and not
terminated, for SB3's bootstrapping). The resets' warm-up beats run in one extra compiled call
for just the finished sub-environments. Seeds from ``seed(s)`` (s + i for sub-environment i)
and options from ``set_options`` apply at the next ``reset()``, as in SB3's DummyVecEnv.
"""
from __future__ import annotations

from typing import Any, Sequence

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices, VecEnvObs, VecEnvStepReturn

from viscogym.envs.engine import check_seed, option_rows
from viscogym.envs.vector_env import ViscotaxisVectorEnv


class SB3VecEnv(VecEnv):
    """stable-baselines3 view of a :class:`~viscogym.envs.vector_env.ViscotaxisVectorEnv`.

    ``venv`` is a native vector env, or an env id (then ``num_envs`` and ``**kwargs`` go to
    ``gymnasium.make_vec``).
    """

    def __init__(self, venv: ViscotaxisVectorEnv | str = "Viscotaxis-v0", num_envs: int | None = None, **kwargs):
        if isinstance(venv, str):
            venv = gym.make_vec(venv, num_envs=1 if num_envs is None else num_envs,
                                vectorization_mode="vector_entry_point", **kwargs)
        elif num_envs is not None or kwargs:
            raise TypeError("num_envs and keyword arguments apply only when venv is an env id")
        venv = venv.unwrapped
        if not isinstance(venv, ViscotaxisVectorEnv):
            raise TypeError(f"SB3VecEnv wraps a ViscotaxisVectorEnv, not {type(venv).__name__}")
        self.venv = venv
        self.engine = venv.engine
        self._all = np.arange(venv.num_envs)
        self._actions = None
        super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)
        self.metadata = dict(venv.metadata)

    # -- VecEnv API ---------------------------------------------------------------------------
    def reset(self) -> VecEnvObs:
        engine = self.engine
        for i in self._all:
            engine.seed(int(i), self._seeds[i])
        engine.reset(self._all, [option_rows(opts, 1)[0] if opts else {} for opts in self._options])
        self.reset_infos = engine.info_list(self._all)
        self._reset_seeds()
        self._reset_options()
        return engine.obs.copy()

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self) -> VecEnvStepReturn:
        engine = self.engine
        rewards, terminated, truncated = engine.step(self._all, self._actions)
        dones = terminated | truncated
        infos = engine.info_list(self._all)
        obs = engine.obs.copy()
        done_idx = np.flatnonzero(dones)
        for i in done_idx:
            infos[i]["terminal_observation"] = obs[i].copy()
            infos[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
        if done_idx.size:
            for i in done_idx:
                engine.seed(int(i), None)
            engine.reset(done_idx)
            obs[done_idx] = engine.obs[done_idx]
            for i in done_idx:
                self.reset_infos[i] = engine.info(int(i))
        return obs, rewards.astype(np.float32), dones, infos

    def close(self) -> None:
        self.venv.close()

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        value = getattr(self.venv, attr_name)
        return [value for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        if indices is not None and sorted(self._get_indices(indices)) != list(range(self.num_envs)):
            raise ValueError("SB3VecEnv: attributes are shared by all sub-environments; set them for all")
        if not hasattr(self.venv, attr_name):      # a new attribute nobody reads would change nothing
            raise AttributeError(f"SB3VecEnv.set_attr: the vector env has no attribute {attr_name!r} (scene values "
                                 f"are set when it is made, e.g. SB3VecEnv(env_id, {attr_name}=...))")
        setattr(self.venv, attr_name, value)

    def seed(self, seed: int | None = None) -> Sequence[None | int]:
        """Sub-environment i is reset with ``seed + i`` at the next ``reset()`` (SB3's rule)."""
        seed = check_seed(seed)            # the vector env's own check: an integer >= 0, or None
        if seed is not None and seed > 2 ** 32 - 1 - self.num_envs:
            raise ValueError(f"seed = {seed}: must be <= {2 ** 32 - 1 - self.num_envs} (seed + i for each of "
                             f"{self.num_envs} sub-environments)")
        return super().seed(seed)

    def env_method(self, method_name: str, *method_args, indices: VecEnvIndices = None, **method_kwargs) -> list[Any]:
        result = getattr(self.venv, method_name)(*method_args, **method_kwargs)
        return [result for _ in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        frames = self.venv.render()
        return [None] * self.num_envs if frames is None else list(frames)
