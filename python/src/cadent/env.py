"""One cadent environment as a :class:`gymnasium.Env`.

The world, its physics, its domain-shift keys and its task automaton (DFA)
are cadent's own, stepped in Rust: a rollout from Python is the rollout
``cadent rollout`` prints for the same seed and actions, row for row.
"""

from __future__ import annotations

import json
import math
import operator
import os
from typing import Any, Mapping, Optional, Sequence, Union

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from . import _cadent

#: Gymnasium id -> cadent environment kind (``env.kind`` of its file), in
#: the order of cadent's environment registry (each registry row names its id).
ENVIRONMENTS = dict(_cadent.GYM_IDS)

#: cadent kind -> the names of its context features, in the crate's order
#: (empty: the environment has none; ``context_in_obs`` needs some).
CONTEXT_FEATURES = {kind: tuple(names) for kind, names in _cadent.CONTEXT_FEATURES}

ACTION_MODES = ("discrete", "continuous")
OBSERVATION_MODES = ("vector", "tabular")
VARIANTS = ("target", "source")

Overrides = Union[None, Mapping[str, Any], Sequence[str]]


def kind_of(name: str) -> str:
    """The cadent kind of a Gymnasium id (``cadent/WarehouseRobotics-v0``) or of a kind name."""
    if name in ENVIRONMENTS:
        return ENVIRONMENTS[name]
    if name in ENVIRONMENTS.values():
        return name
    raise ValueError(
        f"unknown cadent environment {name!r}: use one of "
        + ", ".join(list(ENVIRONMENTS) + list(ENVIRONMENTS.values()))
    )


def _toml(value: Any, key: str) -> str:
    """A Python value as the TOML literal ``--set KEY=VALUE`` would read."""
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        v = float(value)
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, (list, tuple, np.ndarray)):
        return "[" + ", ".join(_toml(v, key) for v in list(value)) + "]"
    if isinstance(value, Mapping):
        return "{ " + ", ".join(f"{json.dumps(str(k))} = {_toml(v, key)}" for k, v in value.items()) + " }"
    raise ValueError(f"override `{key}`: cannot express {value!r} ({type(value).__name__}) as a TOML value")


def format_overrides(overrides: Overrides) -> list:
    """``{"target.physics.gravity": 12.0}`` (or ``["target.physics.gravity=12"]``)
    as the ``KEY=VALUE`` strings of ``cadent ... --set``."""
    if overrides is None:
        return []
    if isinstance(overrides, Mapping):
        out = []
        for k, v in overrides.items():
            if not isinstance(k, str) or not k or "=" in k:
                raise ValueError(f"override key {k!r}: expected a dotted key such as 'target.physics.gravity'")
            out.append(f"{k}={_toml(v, k)}")
        return out
    if isinstance(overrides, str):
        raise ValueError("overrides: give a dict {key: value} or a list of 'KEY=VALUE' strings, not one string")
    out = []
    for o in overrides:
        if not isinstance(o, str):
            raise ValueError(f"override {o!r}: expected a 'KEY=VALUE' string")
        out.append(o)
    return out


def _check_choice(what: str, value: Any, allowed: Sequence[str]) -> str:
    if value not in allowed:
        raise ValueError(f"{what} must be one of {', '.join(map(repr, allowed))}, not {value!r}")
    return value


def _entropy() -> int:
    return int.from_bytes(os.urandom(8), "little") >> 1


def _check_seed(seed: Optional[int]) -> Optional[int]:
    if seed is None:
        return None
    s = operator.index(seed)
    if not 0 <= s < 2**64:
        raise ValueError(f"seed must be an integer in [0, 2**64), not {seed!r}")
    return s


def _check_instance(instance: Any, what: str = "instance", optional: bool = True) -> Optional[int]:
    """An instance id: a non-negative integer (below 2**63), or (``optional``) None."""
    if instance is None and optional:
        return None
    alt = " (or None)" if optional else ""
    try:
        if isinstance(instance, (bool, np.bool_)):
            raise TypeError
        i = operator.index(instance)
    except TypeError:
        raise ValueError(f"{what} must be a non-negative integer instance id{alt}, not {instance!r}") from None
    if not 0 <= i < 2**63:
        raise ValueError(f"{what} must be a non-negative integer instance id below 2**63{alt}, not {instance!r}")
    return i


def _check_split(split: Any) -> Optional[str]:
    """A split name (checked against the environment's splits in Rust), or None."""
    if split is None or isinstance(split, str):
        return split
    raise ValueError(f"split must be a split name such as 'test' (or None), not {split!r}")


def _check_context(kind: str, context_in_obs: Any) -> bool:
    if not isinstance(context_in_obs, (bool, np.bool_)):
        raise ValueError(f"context_in_obs must be True or False, not {context_in_obs!r}")
    if context_in_obs and not CONTEXT_FEATURES.get(kind):
        with_context = [k for k, f in CONTEXT_FEATURES.items() if f]
        raise ValueError(
            f"context_in_obs: {kind} has no context features; context_in_obs=True is for "
            + " and ".join(with_context)
        )
    return bool(context_in_obs)


class Spaces:
    """The Gymnasium spaces and lookup tables of one environment description."""

    def __init__(self, spec: dict, action: str, observation: str, context_in_obs: bool = False):
        self.spec = spec
        self.action = _check_choice("action", action, ACTION_MODES)
        self.observation = _check_choice("observation", observation, OBSERVATION_MODES)
        if action == "continuous" and spec["continuous_dim"] == 0:
            raise ValueError(
                f"{spec['kind']} has discrete actions only ({', '.join(spec['actions'])}); "
                'action="continuous" is for mountain_car_collection and warehouse_robotics'
            )
        if observation == "vector":
            low = np.array([o[1] for o in spec["obs"]], dtype=np.float64)
            high = np.array([o[2] for o in spec["obs"]], dtype=np.float64)
            self.observation_space = spaces.Box(low=low, high=high, dtype=np.float64)
        else:
            self.observation_space = spaces.Discrete(spec["n_states"])
        if action == "continuous":
            d = spec["continuous_dim"]
            self.action_space = spaces.Box(low=-1.0, high=1.0, shape=(d,), dtype=np.float32)
        else:
            self.action_space = spaces.Discrete(len(spec["actions"]))
        self.accepting = list(spec["dfa_accepting"])
        ctx = spec["context"]
        self.context_names = [c[0] for c in ctx]
        self.context_values = np.array([c[1] for c in ctx], dtype=np.float64)
        self.context_in_obs = context_in_obs
        if context_in_obs:
            self.context_space = spaces.Box(
                low=np.array([c[2] for c in ctx], dtype=np.float64),
                high=np.array([c[3] for c in ctx], dtype=np.float64),
                dtype=np.float64,
            )
            # CARL's convention: the observation and the context side by side.
            self.observation_space = spaces.Dict({"obs": self.observation_space, "context": self.context_space})


class CadentEnv(gym.Env):
    """A cadent environment (grid world, rapier2d physics world, or classic mountain car).

    Args:
        name: a Gymnasium id (``"cadent/MountainCarCollection-v0"``) or a
            cadent kind (``"mountain_car_collection"``); ``gym.make`` passes it.
        variant: ``"target"`` (the student's task, default) or ``"source"``
            (the teacher's).
        overrides: ``{"target.physics.gravity": 12.0, ...}``: the dotted keys
            of ``--set``, or a list of ``"KEY=VALUE"`` strings. A bad key or
            value raises ``ValueError`` with the CLI's message.
        env_file: path to an (edited) environment file of this kind, instead
            of the built-in one.
        action: ``"discrete"`` (``Discrete(n)``) or, for the two rapier
            worlds, ``"continuous"``: a ``Box(-1, 1)`` of float32, the push
            as a fraction of the engine force (rover, 1-D) or of the motor
            force (warehouse, 2-D ``(east, north)``). The discrete actions
            are exactly the continuous points they stand for
            (``info`` of :meth:`action_point`).
        observation: ``"vector"`` (a float64 ``Box`` with the bounds of the
            environment's observation table) or ``"tabular"`` (the
            discretized state index, ``Discrete(n_states)``).
        render_mode: ``None`` or ``"rgb_array"`` (the scene with the agent,
            an ``(H, W, 3)`` uint8 array of width ``render_width``).
        instance: a generated instance id (``source.instance = N`` /
            ``target.instance = N`` of the file, for the chosen ``variant``):
            the world ``cadent rollout --instance N`` plays. Any id is an
            instance; the splits of ``[instances]`` say which ids are for
            what.
        split: a split name of the file's ``[instances]`` (``"train"``,
            ``"validation"``, ``"test"``; the physics worlds also
            ``"test_interpolation"``, ``"test_extrapolation"``,
            ``"test_extrapolation_all"``). With ``instance``, the id must
            lie in the split (else ``ValueError`` naming the id, the split
            and its range); alone, it means the split's first id. Neither
            ``instance`` nor ``split``: the file's hand-made world, exactly
            as without these arguments. The classic mountain car has no
            generator and refuses both.
        context_in_obs: (physics worlds only) the observation becomes a
            ``Dict`` with ``"obs"`` (the usual observation) and
            ``"context"`` (a float64 ``Box`` of the world's context
            features, ``context_names``, in the crate's order, bounded by
            the generator's declared range of each), as CARL does. The
            hand-made world has context values too.

    ``info`` carries ``labels`` (the step's DFA labels, in the order the DFA
    consumes them), ``dfa_state`` (int), ``tabular_index`` (int),
    ``instance`` (the generated instance id, ``None`` for the hand-made
    world) and, on the step that ends an episode, ``success`` (the DFA
    state is accepting).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(
        self,
        name: str = "mountain_car_collection",
        variant: str = "target",
        overrides: Overrides = None,
        env_file: Optional[Union[str, os.PathLike]] = None,
        action: str = "discrete",
        observation: str = "vector",
        render_mode: Optional[str] = None,
        render_width: int = 600,
        instance: Optional[int] = None,
        split: Optional[str] = None,
        context_in_obs: bool = False,
    ):
        self.kind = kind_of(name)
        _check_choice("variant", variant, VARIANTS)
        if render_mode is not None:
            _check_choice("render_mode", render_mode, self.metadata["render_modes"])
        context_in_obs = _check_context(self.kind, context_in_obs)
        self.render_mode = render_mode
        self.render_width = int(render_width)
        self._raw = _cadent.RawEnv(
            self.kind,
            variant,
            format_overrides(overrides),
            None if env_file is None else os.fspath(env_file),
            _entropy(),
            _check_instance(instance),
            _check_split(split),
        )
        sp = Spaces(self._raw.spec(), action, observation, context_in_obs)
        self._spaces = sp
        self.cadent_spec = sp.spec
        self.variant = variant
        self.action_mode = sp.action
        self.observation_mode = sp.observation
        self.observation_space = sp.observation_space
        self.action_space = sp.action_space
        self.context_in_obs = context_in_obs
        #: The generated instance this environment plays (None: the hand-made world).
        self.instance = sp.spec["instance"]
        self._context = sp.context_values
        self._accepting = sp.accepting
        self._seeded = False
        self._last_obs: Optional[list] = None

    # ---- descriptions
    @property
    def labels(self) -> list:
        """The label alphabet (the DFA's Σ), by label id."""
        return list(self.cadent_spec["labels"])

    @property
    def dfa_states(self) -> list:
        """The DFA's state names, by ``info["dfa_state"]``."""
        return list(self.cadent_spec["dfa_states"])

    @property
    def action_names(self) -> list:
        return list(self.cadent_spec["actions"])

    @property
    def obs_names(self) -> list:
        return [o[0] for o in self.cadent_spec["obs"]]

    @property
    def context_names(self) -> list:
        """The context features' names, in the order of ``obs["context"]``
        (empty for the environments without context features)."""
        return [c[0] for c in self.cadent_spec["context"]]

    @property
    def context(self) -> np.ndarray:
        """This world's context feature values (float64, ``context_names`` order)."""
        return self._context.copy()

    @property
    def splits(self) -> dict:
        """The file's ``[instances]`` splits: name -> ``range`` of instance ids."""
        return {name: range(start, end) for name, start, end in self.cadent_spec["splits"]}

    def action_point(self, action: int) -> np.ndarray:
        """The continuous action that discrete ``action`` stands for (rapier worlds)."""
        pts = self.cadent_spec["action_points"]
        if pts is None:
            raise ValueError(f"{self.kind} has discrete actions only")
        return np.array(pts[operator.index(action)], dtype=np.float32)

    # ---- the Gymnasium API
    def _result(self, r):
        obs, reward, terminated, truncated, labels, s, q = r
        self._last_obs = obs
        info = {"labels": labels, "dfa_state": q, "tabular_index": s, "instance": self.instance}
        if terminated or truncated:
            info["success"] = self._accepting[q]
        o = np.array(obs, dtype=np.float64) if self.observation_mode == "vector" else s
        if self.context_in_obs:
            o = {"obs": o, "context": self._context.copy()}
        return o, reward, terminated, truncated, info

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        """Starts an episode. ``reset(seed=k)`` is cadent's ``reset(k)`` (what
        ``cadent rollout --seed k`` plays); the n-th unseeded reset after it
        uses ``derive_seed(k, ENV, n)``, so every sequence is reproducible."""
        super().reset(seed=seed)
        seed = _check_seed(seed)
        if seed is None and not self._seeded:
            seed = int(self.np_random.integers(0, 2**63))
        self._seeded = True
        o, _, _, _, info = self._result(self._raw.reset(seed))
        return o, info

    def step(self, action):
        if self.action_mode == "continuous":
            u = np.asarray(action, dtype=np.float64).reshape(-1)
            d = self.cadent_spec["continuous_dim"]
            if u.shape != (d,):
                raise ValueError(f"invalid continuous action: expected {d} component{'s' if d > 1 else ''}, got {u.size}")
            r = self._raw.step_continuous(u.tolist())
        else:
            r = self._raw.step(_discrete(action))
        return self._result(r)

    def render(self):
        if self.render_mode is None:
            gym.logger.warn(
                "render() called without a render_mode; make the environment with render_mode='rgb_array'"
            )
            return None
        buf, h, w = self._raw.render_rgb(self._last_obs or [], self.render_width)
        return np.frombuffer(buf, dtype=np.uint8).reshape(h, w, 3).copy()


def _discrete(action) -> int:
    """A discrete action as an int (Python int, numpy integer, or a size-1 integer array)."""
    if isinstance(action, np.ndarray):
        if action.size != 1:
            raise ValueError(f"invalid action {action!r}: expected one integer")
        action = action.reshape(()).item()
    try:
        a = operator.index(action)
    except TypeError:
        if not (isinstance(action, (float, np.floating)) and float(action).is_integer()):
            raise ValueError(f"invalid action {action!r}: expected an integer") from None
        a = int(action)
    return max(min(a, 2**63 - 1), -(2**63))  # out of range either way, with the environment's message
