"""Gymnasium registration of the viscogym environments: each id is defined by one scene file.

``import viscogym`` registers them (this module, which imports nothing but gymnasium and reads no
file), so ``gym.make("Viscotaxis-v0")`` works after it. A process that never ran
``import viscogym`` (SB3's SubprocVecEnv workers, gymnasium's AsyncVectorEnv, RLlib env runners)
must name the module in the id, ``gym.make("viscogym:Viscotaxis-v0")``: gymnasium then imports
viscogym first, which registers the ids. ``gym.make_vec(id, num_envs=n)`` returns the native
:class:`viscogym.envs.vector_env.ViscotaxisVectorEnv`.

Each spec carries ``max_episode_steps`` = the scene's ``env.max_beats``, the limit at which the
environment truncates by itself (kept here as data, and held equal to the scene files by
tests/envs/test_registration.py); the TimeLimit that ``gym.make`` adds from it has the same limit,
so it never ends an episode on its own. Shorter episodes: ``max_beats=K``; longer ones need the
TimeLimit raised too: ``gym.make(id, max_beats=K, max_episode_steps=K)``.
"""
from __future__ import annotations

import gymnasium

ENVIRONMENTS: dict[str, str] = {
    "Viscotaxis-v0": "viscotaxis",
    "ViscotaxisRandomGradient-v0": "viscotaxis-random-gradient",
    "ViscotaxisPaper-v0": "viscotaxis-paper",
    "ViscotaxisNoisy-v0": "viscotaxis-noisy",
    "ViscotaxisEgocentric-v0": "viscotaxis-egocentric",
    "ViscotaxisLandscape-v0": "viscotaxis-landscape",
}
"""Registered id -> scene file stem in ``envs/`` (shipped as package data ``viscogym.envs_data``)."""

MAX_EPISODE_STEPS: dict[str, int] = {
    "Viscotaxis-v0": 200,
    "ViscotaxisRandomGradient-v0": 200,
    "ViscotaxisPaper-v0": 200,
    "ViscotaxisNoisy-v0": 200,
    "ViscotaxisEgocentric-v0": 200,
    "ViscotaxisLandscape-v0": 300,
}
"""Registered id -> its scene's ``env.max_beats`` (a test reads the scene files and compares)."""

ENTRY_POINT = "viscogym.envs.env:ViscotaxisEnv"
VECTOR_ENTRY_POINT = "viscogym.envs.vector_env:ViscotaxisVectorEnv"


def register_envs() -> None:
    """Register every id of :data:`ENVIRONMENTS` (idempotent)."""
    for env_id, scene in ENVIRONMENTS.items():
        if env_id in gymnasium.registry:
            continue
        gymnasium.register(env_id, entry_point=ENTRY_POINT, vector_entry_point=VECTOR_ENTRY_POINT,
                           max_episode_steps=MAX_EPISODE_STEPS[env_id], kwargs={"scene": scene})


register_envs()
