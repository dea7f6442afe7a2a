"""Many cadent environments for tabular learners: the product states
``(s, q)`` of every sub-environment as int arrays, in one call.

:class:`TabularVectorEnv` is for learners that index a table
``Q[s, q, a]`` (numpy Q-learning and its transfer variants). It skips
observations, labels and the Gymnasium wrapper: each :meth:`step` returns
one :class:`TabularStep` of flat numpy arrays.

Autoreset is *same-step*: when a sub-environment's episode ends
(``terminated | truncated``), the same :meth:`step` call resets it. Then
``s_next, q_next`` are the transition's last state (what the update
bootstraps from on truncation) and ``s, q`` the new episode's first state
(what the next action is chosen in). Where no episode ended, ``s == s_next``
and ``q == q_next``. Resets after the first follow the same unseeded
sequence as :class:`cadent.VectorEnv` (``reset(seed=k)`` seeds
sub-environment ``i`` with ``k + i``).
"""

from __future__ import annotations

import os
from typing import NamedTuple, Optional, Sequence, Union

import numpy as np

from . import _cadent
from .env import (
    VARIANTS,
    Overrides,
    _check_choice,
    _check_instance,
    _check_seed,
    _check_split,
    _entropy,
    format_overrides,
    kind_of,
)


class TabularStep(NamedTuple):
    """What :meth:`TabularVectorEnv.step` returns; every field has shape ``(num_envs,)``."""

    #: int64: the state to act in next (the reset state where an episode ended).
    s: np.ndarray
    #: int64: the DFA state to act in next.
    q: np.ndarray
    #: float64: the environment's (extrinsic) reward of the transition.
    reward: np.ndarray
    #: bool: the episode ended in a terminal state (no bootstrap).
    terminated: np.ndarray
    #: bool: the episode hit the step limit (bootstrap from ``s_next``).
    truncated: np.ndarray
    #: int64: the transition's next state (before any reset).
    s_next: np.ndarray
    #: int64: the transition's next DFA state (before any reset).
    q_next: np.ndarray


class TabularVectorEnv:
    """``num_envs`` copies of one cadent environment for tabular learners.

    Args:
        name: a Gymnasium id or a cadent kind (grid worlds are the fast case;
            the physics worlds work too, discretized).
        num_envs: number of sub-environments (at least 1).
        variant, overrides, env_file: as :class:`cadent.env.CadentEnv`.
        instance, split: as :class:`cadent.env.CadentEnv`: every
            sub-environment plays generated instance ``instance`` (in
            ``split`` if one is named; ``split`` alone: its first id). One
            instance for all, since the table's shape is that instance's.

    Attributes:
        n_states, n_dfa_states, n_actions: the table's shape
            ``Q[n_states, n_dfa_states, n_actions]``.
        accepting: bool ``(n_dfa_states,)``, the accepting DFA states
            (``accepting[q_next]`` on an ended step is the episode's success).
        instance: the generated instance every sub-environment plays, or
            None for the hand-made world.
    """

    def __init__(
        self,
        name: str,
        num_envs: int,
        variant: str = "target",
        overrides: Overrides = None,
        env_file: Optional[Union[str, os.PathLike]] = None,
        instance: Optional[int] = None,
        split: Optional[str] = None,
    ):
        self.kind = kind_of(name)
        _check_choice("variant", variant, VARIANTS)
        n = int(num_envs)
        if n < 1:
            raise ValueError(f"num_envs must be at least 1, not {num_envs!r}")
        self.num_envs = n
        self.variant = variant
        self._raw = _cadent.RawTabularVecEnv(
            self.kind, n, variant, format_overrides(overrides),
            None if env_file is None else os.fspath(env_file), _entropy(),
            _check_instance(instance), _check_split(split),
        )
        #: The generated instance every sub-environment plays (None: the hand-made world).
        self.instance = self._raw.instance()
        self.n_states, self.n_dfa_states, self.n_actions = self._raw.shape()
        self.accepting = np.array(self._raw.accepting(), dtype=bool)

    def reset(self, seed: Union[None, int, Sequence[Optional[int]]] = None):
        """Resets every sub-environment: ``(s, q)``, int64 ``(num_envs,)`` each.
        ``seed=k`` seeds sub-environment ``i`` with ``k + i``; a list gives one
        seed each (``None`` entries continue their own sequence)."""
        n = self.num_envs
        if seed is None:
            seeds = None
        elif isinstance(seed, (int, np.integer)):
            seeds = [_check_seed(int(seed) + i) for i in range(n)]
        else:
            seeds = [_check_seed(s) for s in seed]
            if len(seeds) != n:
                raise ValueError(f"seed: {len(seeds)} seeds for {n} sub-environments")
        b = np.frombuffer(self._raw.reset(seeds), dtype=np.int64).reshape(2, n)
        return b[0], b[1]

    def step(self, actions) -> TabularStep:
        """Steps every sub-environment with ``actions``, an integer array of
        shape ``(num_envs,)`` (any integer dtype; ``ValueError`` naming
        ``actions`` otherwise, or for an action out of range)."""
        a = actions
        n = self.num_envs
        if not isinstance(a, np.ndarray) or a.dtype != np.int64:
            a = np.asarray(a)
            if a.dtype.kind not in "iu":
                raise ValueError(f"actions: expected an integer array, got dtype {a.dtype}")
            a = a.astype(np.int64)
        if a.shape != (n,):
            raise ValueError(f"actions: expected shape ({n},), got {a.shape}")
        buf = self._raw.step(a.tobytes())
        ints = np.frombuffer(buf, dtype=np.int64, count=4 * n).reshape(4, n)
        reward = np.frombuffer(buf, dtype=np.float64, count=n, offset=32 * n)
        ends = np.frombuffer(buf, dtype=np.bool_, count=2 * n, offset=40 * n).reshape(2, n)
        return TabularStep(ints[0], ints[1], reward, ends[0], ends[1], ints[2], ints[3])
