"""``num_envs`` cadent environments as one :class:`gymnasium.vector.VectorEnv`,
stepped in Rust in one call with the GIL released."""

from __future__ import annotations

import os
from typing import Any, Optional, Sequence, Union

import gymnasium as gym
import numpy as np
from gymnasium.vector.utils import batch_space

from . import _cadent
from .env import (
    VARIANTS,
    CadentEnv,
    Overrides,
    Spaces,
    _check_choice,
    _check_context,
    _check_instance,
    _check_seed,
    _check_split,
    _entropy,
    format_overrides,
    kind_of,
)

try:  # Gymnasium >= 1.1
    from gymnasium.vector import AutoresetMode

    _NEXT_STEP: Any = AutoresetMode.NEXT_STEP
except ImportError:  # pragma: no cover - Gymnasium 1.0
    _NEXT_STEP = "NextStep"


class VectorEnv(gym.vector.VectorEnv):
    """``num_envs`` copies of one cadent environment, stepped in Rust.

    Takes the arguments of :class:`cadent.env.CadentEnv` plus ``num_envs``
    and ``threads`` (worker threads stepping the sub-environments; the
    results do not depend on it). Observations are ``(num_envs, D)`` float64
    (``observation="vector"``) or ``(num_envs,)`` int64 state indices
    (``"tabular"``); rewards float64; terminations and truncations bool.

    Autoreset is Gymnasium 1.x's next-step mode: after a sub-environment's
    episode ends, its next ``step`` resets it (that action is ignored) and
    returns the new episode's first observation with reward 0, not
    terminated, not truncated. ``reset(seed=k)`` seeds sub-environment ``i``
    with ``k + i`` (a list gives one seed each); every later reset of a
    sub-environment follows the same rule as a single environment's
    unseeded reset, so the vector equals ``num_envs`` single environments
    stepped alike.

    ``infos`` holds, per Gymnasium's vector convention (each key with a
    ``_key`` mask): ``labels`` (object array of lists of str),
    ``dfa_state`` and ``tabular_index`` (int64), and ``success`` (bool,
    masked to the sub-environments whose episode ended on this step).

    **Instances.** ``instance=N`` makes every sub-environment play
    generated instance ``N`` (in ``split`` if one is named). ``split`` (a
    split of the file's ``[instances]``) makes them cycle through the
    split's ids, or through ``instances=[...]`` (each id checked to lie in
    ``split`` if one is named): sub-environment ``k``'s ``j``-th episode
    since its last seeded reset plays entry ``(k + j * num_envs) mod L`` of
    the list (``L`` entries), so the sub-environments start on entries
    ``0, 1, ..., num_envs - 1`` and each moves on by ``num_envs`` at every
    reset (autoreset, or an unseeded ``reset()``); a seeded ``reset``
    restarts the cycle, so the same seeds give the same instances and
    trajectories. (A single :class:`CadentEnv` given ``split`` alone plays
    the split's first id.) Each instance is generated once, when the vector
    env is made (on the ``threads`` worker threads), and a sub-environment's
    world is rebuilt when it moves to another. The observation space holds
    every world of the list: each bound is the widest of the worlds',
    ``Discrete`` the largest state count. ``infos["instance"]`` is each
    sub-environment's instance id (int64), or ``None`` (object array) for
    the hand-made world. ``context_in_obs=True`` (physics worlds) gives
    ``Dict`` observations ``{"obs": (num_envs, ...), "context":
    (num_envs, C)}`` as :class:`CadentEnv` does.

    Every action is checked before any sub-environment moves (a bad one
    raises ``ValueError`` naming the sub-environment). A ``RuntimeError``
    from ``step`` (a physics readout that is not finite) leaves the other
    sub-environments stepped but unreported: call ``reset`` after it.
    """

    metadata = {"render_modes": ["rgb_array"], "autoreset_mode": _NEXT_STEP}

    def __init__(
        self,
        name: str,
        num_envs: int,
        variant: str = "target",
        overrides: Overrides = None,
        env_file: Optional[Union[str, os.PathLike]] = None,
        action: str = "discrete",
        observation: str = "vector",
        render_mode: Optional[str] = None,
        render_width: int = 600,
        threads: int = 1,
        instance: Optional[int] = None,
        split: Optional[str] = None,
        instances: Optional[Sequence[int]] = None,
        context_in_obs: bool = False,
    ):
        self.kind = kind_of(name)
        _check_choice("variant", variant, VARIANTS)
        if render_mode is not None:
            _check_choice("render_mode", render_mode, self.metadata["render_modes"])
        context_in_obs = _check_context(self.kind, context_in_obs)
        n = int(num_envs)
        if n < 1:
            raise ValueError(f"num_envs must be at least 1, not {num_envs!r}")
        if instances is not None:
            if isinstance(instances, (str, bytes)) or not hasattr(instances, "__iter__"):
                raise ValueError(f"instances must be a list of instance ids (or None), not {instances!r}")
            instances = [_check_instance(i, "instances: every entry", optional=False) for i in instances]
        self._raw = _cadent.RawVecEnv(
            self.kind,
            n,
            variant,
            format_overrides(overrides),
            None if env_file is None else os.fspath(env_file),
            _entropy(),
            int(threads),
            _check_instance(instance),
            instances,
            _check_split(split),
        )
        sp = Spaces(self._raw.spec(), action, observation, context_in_obs)
        self.cadent_spec = sp.spec
        self.variant = variant
        self.action_mode = sp.action
        self.observation_mode = sp.observation
        self.num_envs = n
        self.render_mode = render_mode
        self.render_width = int(render_width)
        self.single_observation_space = sp.observation_space
        self.single_action_space = sp.action_space
        self.observation_space = batch_space(sp.observation_space, n)
        self.action_space = batch_space(sp.action_space, n)
        self._accepting = np.array(sp.accepting, dtype=bool)
        self.context_in_obs = context_in_obs
        worlds = sp.spec["worlds"]
        #: The instance ids the sub-environments cycle through, in order
        #: (None: they play the hand-made world).
        self.instances = None if worlds[0][0] is None else list(sp.spec["cycle"])
        self._world_ids = None if self.instances is None else np.array([w[0] for w in worlds], dtype=np.int64)
        self._world_context = np.array([w[1] for w in worlds], dtype=np.float64).reshape(len(worlds), -1)
        self._obs_len = len(sp.spec["obs"])
        self._dim = sp.spec["continuous_dim"]
        self._last_obs: Optional[np.ndarray] = None

    labels = CadentEnv.labels
    dfa_states = CadentEnv.dfa_states
    action_names = CadentEnv.action_names
    obs_names = CadentEnv.obs_names
    context_names = CadentEnv.context_names
    splits = CadentEnv.splits

    def _batch(self, out, autoreset: bool):
        obs_b, rew_b, term_b, trunc_b, s_b, q_b, reset_b, labels, world_b = out
        n = self.num_envs
        obs = np.frombuffer(obs_b, dtype=np.float64).reshape(n, self._obs_len)
        self._last_obs = obs
        s = np.frombuffer(s_b, dtype=np.int64)
        q = np.frombuffer(q_b, dtype=np.int64)
        terminated = np.frombuffer(term_b, dtype=np.bool_)
        truncated = np.frombuffer(trunc_b, dtype=np.bool_)
        lab = np.empty(n, dtype=object)
        lab[:] = labels
        ones = np.ones(n, dtype=bool)
        infos: dict = {
            "labels": lab,
            "_labels": ones,
            "dfa_state": q,
            "_dfa_state": ones,
            "tabular_index": s,
            "_tabular_index": ones,
            "_instance": ones,
        }
        world = np.frombuffer(world_b, dtype=np.int64)
        if self._world_ids is None:
            infos["instance"] = np.full(n, None, dtype=object)
        else:
            infos["instance"] = self._world_ids[world]
        ended = terminated | truncated
        if autoreset and ended.any():
            infos["success"] = self._accepting[q] & ended
            infos["_success"] = ended
        o = obs if self.observation_mode == "vector" else s.copy()
        if self.context_in_obs:
            o = {"obs": o, "context": self._world_context[world]}
        return o, np.frombuffer(rew_b, dtype=np.float64), terminated, truncated, infos

    def reset(
        self,
        *,
        seed: Union[None, int, Sequence[Optional[int]]] = None,
        options: Optional[dict] = None,
    ):
        """Resets every sub-environment (``seed``: an int ``k`` seeds
        sub-environment ``i`` with ``k + i``; a list gives one seed each)."""
        if seed is None:
            seeds = None
        elif isinstance(seed, (int, np.integer)):
            super().reset(seed=int(seed))
            seeds = [_check_seed(int(seed) + i) for i in range(self.num_envs)]
        else:
            seeds = [_check_seed(s) for s in seed]
            if len(seeds) != self.num_envs:
                raise ValueError(f"reset: {len(seeds)} seeds for {self.num_envs} sub-environments")
        obs, _, _, _, infos = self._batch(self._raw.reset(seeds), autoreset=False)
        return obs, infos

    def step(self, actions):
        n = self.num_envs
        if self.action_mode == "continuous":
            a = np.asarray(actions, dtype=np.float64)
            if a.size != n * self._dim:
                raise ValueError(
                    f"step: expected actions of shape ({n}, {self._dim}), got {np.shape(actions)}"
                )
            raw = self._raw.step(np.ascontiguousarray(a.reshape(n, self._dim)).tobytes(), True)
        else:
            a = np.asarray(actions)
            if a.shape != (n,):
                raise ValueError(f"step: expected actions of shape ({n},), got {a.shape}")
            if not (np.issubdtype(a.dtype, np.integer) or a.dtype == np.bool_):
                if not (np.issubdtype(a.dtype, np.floating) and np.all(np.mod(a, 1) == 0)):
                    raise ValueError(f"step: discrete actions must be integers, got {a.dtype}")
            raw = self._raw.step(np.ascontiguousarray(a, dtype=np.int64).tobytes(), False)
        return self._batch(raw, autoreset=True)

    def render(self):
        """One ``(H, W, 3)`` uint8 frame per sub-environment (``render_mode="rgb_array"``)."""
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; use render_mode='rgb_array'")
            return None
        frames = []
        for i in range(self.num_envs):
            obs = [] if self._last_obs is None else self._last_obs[i].tolist()
            buf, h, w = self._raw.render_rgb(i, obs, self.render_width)
            frames.append(np.frombuffer(buf, dtype=np.uint8).reshape(h, w, 3).copy())
        return tuple(frames)
