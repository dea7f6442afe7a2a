"""cadent: physics-backed transfer-learning worlds as Gymnasium environments.

Importing ``cadent`` registers the Gymnasium ids (``gym.make("cadent:cadent/X-v0")``
imports it for you)::

    cadent/BlindCraftsman-v0        grid world
    cadent/DungeonQuest-v0          grid maze
    cadent/MountainCarCollection-v0 rapier2d rover (discrete or continuous)
    cadent/WarehouseRobotics-v0     rapier2d robot (discrete or continuous)
    cadent/MountainCar-v0           Gymnasium's MountainCar-v0 dynamics, in Rust

Each takes ``variant``, ``overrides``, ``env_file``, ``action``,
``observation``, ``render_mode``, and ``instance`` / ``split`` (a generated
task instance) and ``context_in_obs`` (the physics worlds' context features
beside the observation) (see :class:`cadent.env.CadentEnv`).
``gym.make_vec(id, num_envs, vectorization_mode="vector_entry_point")`` and
:class:`cadent.VectorEnv` step many copies in Rust in one call (with
``split=`` / ``instances=``, cycling through generated instances);
:class:`cadent.TabularVectorEnv` gives tabular learners the product states
``(s, q)`` as int arrays.

For research from Python: :class:`cadent.Teacher` reads (or trains) the
teacher the command line uses, as numpy arrays, with the inter-task mapping
χ; :class:`cadent.Recorder` writes a method written in Python as a cadent
run that ``cadent plot`` compares with the built-in ones; and the ``cadent``
script (``python -m cadent``) is the command line itself.
"""

import json as _json
import os as _os

import gymnasium as _gym

from . import _cadent
from ._cadent import KINDS, __version__
from .env import ENVIRONMENTS, CadentEnv, format_overrides, kind_of
from .recorder import Recorder
from .tabular import TabularStep, TabularVectorEnv
from .teacher import Teacher
from .vector import VectorEnv

__all__ = [
    "CadentEnv",
    "VectorEnv",
    "TabularVectorEnv",
    "TabularStep",
    "Teacher",
    "Recorder",
    "METHODS",
    "hyperparameters",
    "resolved_config",
    "ENVIRONMENTS",
    "KINDS",
    "format_overrides",
    "register_envs",
    "__version__",
]


#: The built-in methods' names (an external run may not take one).
METHODS = tuple(_cadent.METHODS)


def resolved_config(env: str, overrides=None, env_file=None) -> dict:
    """The resolved environment file of ``env`` (a cadent name or a
    Gymnasium id) with ``overrides`` (the keys of ``--set``) or an edited
    ``env_file``: what a run's manifest records as ``config``."""
    return _json.loads(
        _cadent.resolved_config(kind_of(env), format_overrides(overrides), None if env_file is None else _os.fspath(env_file))
    )


def hyperparameters(env: str, method: str, overrides=None, env_file=None) -> dict:
    """What built-in ``method`` uses in ``env``: ``{"learning": {...},
    "transfer": {...}}``, the shared ``[learning]`` values and the
    ``[transfer]`` values with the method's own table applied (so a method
    written in Python can run with exactly the built-in one's settings)."""
    return _json.loads(
        _cadent.hyperparameters(
            kind_of(env), method, format_overrides(overrides), None if env_file is None else _os.fspath(env_file)
        )
    )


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
