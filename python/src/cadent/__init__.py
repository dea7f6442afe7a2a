"""cadent: physics-backed transfer-learning worlds as Gymnasium environments.

Importing ``cadent`` registers the Gymnasium ids (``gym.make("cadent:cadent/X-v0")``
imports it for you)::

    cadent/BlindCraftsman-v0        grid world
    cadent/DungeonQuest-v0          grid maze
    cadent/MountainCarCollection-v0 rapier2d rover (discrete or continuous)
    cadent/WarehouseRobotics-v0     rapier2d robot (discrete or continuous)
    cadent/MountainCar-v0           Gymnasium's MountainCar-v0 dynamics, in Rust

Each takes ``variant``, ``overrides``, ``env_file``, ``action``,
``observation`` and ``render_mode`` (see :class:`cadent.env.CadentEnv`).
``gym.make_vec(id, num_envs, vectorization_mode="vector_entry_point")`` and
:class:`cadent.VectorEnv` step many copies in Rust in one call.
"""

import gymnasium as _gym

from ._cadent import KINDS, __version__
from .env import ENVIRONMENTS, CadentEnv, format_overrides
from .vector import VectorEnv

__all__ = ["CadentEnv", "VectorEnv", "ENVIRONMENTS", "KINDS", "format_overrides", "register_envs", "__version__"]


def register_envs() -> None:
    """Registers every cadent id with Gymnasium (idempotent)."""
    for env_id, kind in ENVIRONMENTS.items():
        if env_id in _gym.registry:
            continue
        _gym.register(
            id=env_id,
            entry_point="cadent.env:CadentEnv",
            vector_entry_point="cadent.vector:VectorEnv",
            kwargs={"name": kind},
        )


register_envs()
