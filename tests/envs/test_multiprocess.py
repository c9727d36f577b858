"""Multiprocess vector envs with every start method, after the parent has run the parallel kernel.

numba's GNU OpenMP layer cannot be restarted in a forked child; the simulation runs the serial
kernel there (viscogym.simulation.threads). The reference is the same envs stepped in this process
(SyncVectorEnv): the subprocesses must give the same observations and rewards bit for bit.
"""
from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import viscogym  # noqa: F401  (registers the ids)

ENV_ID = "ViscotaxisRandomGradient-v0"
KW = {"beads": 10}
ACTIONS = np.array([[0.5], [-1.0]], dtype=np.float32)


def _start_openmp_here():
    """Step the batched (parallel) kernel in this process, as a trainer's evaluation env would."""
    import numba

    venv = gym.make_vec(ENV_ID, num_envs=2, vectorization_mode="vector_entry_point", **KW)
    venv.reset(seed=1)
    venv.step(ACTIONS)
    venv.close()
    assert numba.threading_layer() in ("omp", "tbb", "workqueue")


def _rollout(venv, steps=3):
    obs, _ = venv.reset(seed=11)
    out = [obs]
    for _ in range(steps):
        obs, rew, term, trunc, _ = venv.step(ACTIONS)
        out += [obs, rew[:, None]]
    venv.close()
    return np.concatenate(out, axis=1)


@pytest.fixture(scope="module")
def reference():
    _start_openmp_here()
    return _rollout(gym.make_vec(ENV_ID, num_envs=2, vectorization_mode="sync", **KW))


@pytest.mark.bad_input(
    'multiprocess vector envs after the parent ran the batched kernel',
    '`AsyncVectorEnv`, `SubprocVecEnv`, pools',
    'work with fork, forkserver and spawn (forked children run the serial kernel, see numerics.md)',
    section='runs',
    also=('tests/envs/test_multiprocess.py::test_sb3_subproc_vec_env_with_fork',))
@pytest.mark.slow
@pytest.mark.parametrize("method", ["fork", "forkserver", "spawn"])
def test_async_vector_env_with_every_start_method(method, reference):
    venv = gym.make_vec(ENV_ID, num_envs=2, vectorization_mode="async", vector_kwargs={"context": method}, **KW)
    np.testing.assert_array_equal(_rollout(venv), reference)


def _batched_positions():
    """Two swimmers stepped together (the batched kernel) for one beat."""
    from viscogym.simulation import Swimmers, load_scene

    sw = Swimmers(load_scene("paper-symmetric", {"flagellum.beads": 10, "integrator.kind": "implicit"}), batch=2)
    sw.c0[:] = [0.0, 0.1]
    sw.advance(1)
    return sw.pos.copy()


@pytest.mark.slow
@pytest.mark.parametrize("method", ["fork", "forkserver", "spawn"])
def test_batched_kernel_in_a_worker_process(method, reference):
    """A pool worker stepping a batch (the parallel kernel, unless forked from an OpenMP parent)."""
    import multiprocessing

    with multiprocessing.get_context(method).Pool(1) as pool:
        in_worker = pool.apply_async(_batched_positions).get(timeout=60)   # a worker that aborts or hangs fails
    np.testing.assert_array_equal(in_worker, _batched_positions())


@pytest.mark.slow
def test_sb3_subproc_vec_env_with_fork(reference):
    from stable_baselines3.common.vec_env import SubprocVecEnv

    venv = SubprocVecEnv([lambda: gym.make(ENV_ID, **KW) for _ in range(2)], start_method="fork")
    venv.seed(11)
    first = venv.reset()
    obs, rew, _, _ = venv.step(ACTIONS)
    venv.close()
    d = first.shape[1]
    np.testing.assert_array_equal(first, reference[:, :d])              # SB3 seeds env i with 11 + i, too
    np.testing.assert_array_equal(obs, reference[:, d:2 * d])
    np.testing.assert_array_equal(rew, reference[:, 2 * d])
