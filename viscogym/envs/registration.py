"""Gymnasium registration of the viscogym environments: each id is defined by one scene file.

``import viscogym`` registers them, so ``gym.make("Viscotaxis-v0")`` and
``gym.make("viscogym:Viscotaxis-v0")`` both work; ``gym.make_vec(id, num_envs=n)`` returns the
native :class:`viscogym.envs.vector_env.ViscotaxisVectorEnv`.
"""
from __future__ import annotations

import gymnasium

ENVIRONMENTS: dict[str, str] = {
    "Viscotaxis-v0": "viscotaxis",
    "ViscotaxisRandomGradient-v0": "viscotaxis-random-gradient",
    "ViscotaxisPaper-v0": "viscotaxis-paper",
}
"""Registered id -> scene file stem in ``envs/`` (shipped as package data ``viscogym.envs_data``)."""

ENTRY_POINT = "viscogym.envs.env:ViscotaxisEnv"
VECTOR_ENTRY_POINT = "viscogym.envs.vector_env:ViscotaxisVectorEnv"


def register_envs() -> None:
    """Register every id of :data:`ENVIRONMENTS` (idempotent)."""
    for env_id, scene in ENVIRONMENTS.items():
        if env_id in gymnasium.registry:
            continue
        gymnasium.register(env_id, entry_point=ENTRY_POINT, vector_entry_point=VECTOR_ENTRY_POINT,
                           kwargs={"scene": scene})


register_envs()
