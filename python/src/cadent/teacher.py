"""The teacher of the command line as numpy arrays.

``Teacher.load(results, env)`` reads ``results/<env>/teacher.json`` and
``teacher-q.bin``, the files ``cadent teacher``, ``cadent run`` and
``cadent experiment`` write, and refuses them as ``cadent rollout --policy
teacher`` does: a missing teacher, one trained for a different
configuration of the source task, or a Q-table that does not belong to its
artifact (a torn pair from an interrupted save) raise ``ValueError``.
``Teacher.train(env, ...)`` trains one as ``cadent teacher`` would and saves
it where the command line finds it.

Arrays (read-only, C order):

=================  ===========================  =========  ============================================
attribute          shape                        dtype      meaning
=================  ===========================  =========  ============================================
``q``              ``(S_source, |Q|, |A|)``     float64    the teacher's Q-table on the source variant
``q_ad``           ``(|Q|, |Q|)``               float64    ``Q_AD(q, q')`` (paper eq. 4), 0 where unseen
``q_ad_count``     ``(|Q|, |Q|)``               int64      distinct ``(s, a)`` pairs averaged into it
``pi``             ``(|Q|, |A|)``               float64    ``π_T(a | q)`` (eq. 3); NaN rows outside the teacher's domain
``pi_known``       ``(|Q|,)``                   bool       rows of ``pi`` that are defined
``phi``            ``(|Q|,)``                   float64    ``Φ(q)`` of ``ad_potential``; 0 outside the domain (as the learner uses it)
``phi_known``      ``(|Q|,)``                   bool       entries of ``phi`` the teacher visited
``curve``          dict of ``(episodes,)``      mixed      training curve: ``episode``, ``return``, ``steps``, ``success``
``chi``            ``(S_target,)``              int64      the inter-task mapping χ: target state → source state
=================  ===========================  =========  ============================================

plus ``greedy_success`` (float), ``solved``, ``seed``, ``episodes_trained``,
``tau``, ``dfa_states``, ``actions`` and ``artifact`` (the whole
``teacher.json`` as a dict).
"""

from __future__ import annotations

import json
import os
from typing import Optional, Union

import numpy as np

from . import _cadent
from .env import Overrides, format_overrides, kind_of

PathLike = Union[str, os.PathLike]


def _ro(a: np.ndarray) -> np.ndarray:
    a.flags.writeable = False
    return a


class Teacher:
    """A teacher read from a results directory (see the module documentation).

    Use :meth:`load` or :meth:`train`; ``overrides`` and ``env_file`` must
    be those the teacher was (or is to be) trained with.
    """

    def __init__(self, raw, kind: str, overrides, env_file):
        self._raw = raw
        self.kind = kind
        self._overrides = overrides
        self._env_file = env_file
        a = json.loads(raw.artifact_json())
        self.artifact = a
        self.path = raw.path()
        self.env = a["env"]
        self.seed = a["seed"]
        self.episodes_trained = a["episodes_trained"]
        self.greedy_success = float(a["greedy_success"])
        self.solved = bool(a["solved"])
        self.tau = float(a["tau"])
        self.dfa_states = list(a["dfa_states"])
        self.actions = list(a["actions"])
        self.teacher_hash = a["teacher_hash"]
        shape = tuple(raw.shape())
        self.q = _ro(np.frombuffer(raw.q_bytes(), dtype=np.float64).reshape(shape))
        k = a["knowledge"]
        nq, na = k["n_q"], k["n_actions"]
        self.q_ad = _ro(np.array(k["q_ad"], dtype=np.float64).reshape(nq, nq))
        self.q_ad_count = _ro(np.array(k["q_ad_count"], dtype=np.int64).reshape(nq, nq))
        pol = k["policy"]
        self.pi_known = _ro(np.array([p is not None for p in pol], dtype=bool))
        self.pi = _ro(np.array([p if p is not None else [np.nan] * na for p in pol], dtype=np.float64).reshape(nq, na))
        pot = k.get("potential") or [None] * nq
        self.phi_known = _ro(np.array([p is not None for p in pot], dtype=bool))
        self.phi = _ro(np.array([0.0 if p is None else p for p in pot], dtype=np.float64))
        c = a["curve"]
        self.curve = {
            "episode": _ro(np.array([p["episode"] for p in c], dtype=np.int64)),
            "return": _ro(np.array([p["return"] for p in c], dtype=np.float64)),
            "steps": _ro(np.array([p["steps"] for p in c], dtype=np.int64)),
            "success": _ro(np.array([p["success"] for p in c], dtype=bool)),
        }
        self._chi: Optional[np.ndarray] = None

    def __repr__(self) -> str:
        return (
            f"Teacher({self.env!r}, seed={self.seed}, greedy_success={self.greedy_success:.2f}, "
            f"q{self.q.shape}, path={os.fspath(self.path)!r})"
        )

    # ---- getting one
    @classmethod
    def load(cls, results: PathLike, env: str, overrides: Overrides = None, env_file: Optional[PathLike] = None) -> "Teacher":
        """The teacher ``cadent`` saved in ``results`` for ``env`` (a cadent
        name or a Gymnasium id)."""
        kind = kind_of(env)
        ov = format_overrides(overrides)
        ef = None if env_file is None else os.fspath(env_file)
        return cls(_cadent.RawTeacher.load(os.fspath(results), kind, ov, ef), kind, ov, ef)

    @classmethod
    def train(
        cls,
        env: str,
        variant: str = "source",
        overrides: Overrides = None,
        seed: Optional[int] = None,
        episodes: Optional[int] = None,
        out: PathLike = "results",
        env_file: Optional[PathLike] = None,
    ) -> "Teacher":
        """Trains a teacher as ``cadent teacher ENV --out OUT [--seed S]
        [--episodes N]`` does (replacing a saved one) and returns it.
        ``seed`` and ``episodes`` default to the file's ``teacher.seed`` and
        ``teacher.episodes``; ``variant`` must be ``"source"`` (teachers learn
        the source task: change it with ``overrides={"source....": ...}``)."""
        if variant != "source":
            raise ValueError(
                f"variant: a teacher is trained on the source variant, not {variant!r}; "
                "change the source with overrides={'source.<key>': value}"
            )
        kind = kind_of(env)
        ov = format_overrides(overrides)
        ef = None if env_file is None else os.fspath(env_file)
        for name, v in (("seed", seed), ("episodes", episodes)):
            if v is not None and (not isinstance(v, (int, np.integer)) or v < 0):
                raise ValueError(f"{name}: expected a non-negative integer, got {v!r}")
        raw = _cadent.RawTeacher.train(
            os.fspath(out), kind, ov, ef, None if seed is None else int(seed), None if episodes is None else int(episodes)
        )
        return cls(raw, kind, ov, ef)

    # ---- the mapping
    @property
    def chi(self) -> np.ndarray:
        """χ, int64 ``(S_target,)``: the source state of each target
        tabular state (``ValueError`` if the file's variants have no mapping)."""
        if self._chi is None:
            self._chi = _ro(np.frombuffer(self._raw.chi_bytes(), dtype=np.int64))
        return self._chi

    def _target_states(self, obs) -> np.ndarray:
        a = np.asarray(obs)
        if a.dtype.kind in "iu":
            if a.ndim != 1:
                raise ValueError(f"obs: target tabular indices must have shape (n,), got {a.shape}")
            n = self.chi.shape[0]
            if a.size and (a.min() < 0 or a.max() >= n):
                raise ValueError(f"obs: tabular indices must lie in 0..{n}")
            return a.astype(np.int64, copy=False)
        if a.dtype.kind != "f":
            raise ValueError(f"obs: expected float observations or int tabular indices, got dtype {a.dtype}")
        _, d = self._raw.target_shape()
        if a.ndim != 2 or a.shape[1] != d:
            raise ValueError(f"obs: target observations must have shape (n, {d}), got {a.shape}")
        a = np.ascontiguousarray(a, dtype=np.float64)
        return np.frombuffer(self._raw.state_indices(a.tobytes(), a.shape[0]), dtype=np.int64)

    def mapped_state(self, obs) -> np.ndarray:
        """χ of a batch of target observations: int64 ``(n,)`` source states.
        ``obs`` is float ``(n, D)`` target observations (as the vector env
        returns them) or int ``(n,)`` target tabular indices."""
        return self.chi[self._target_states(obs)]

    def mapped_q(self, obs, dfa_state=None) -> np.ndarray:
        """``Q_T(χ(s), q, ·)`` for a batch: float64 ``(n, |Q|, |A|)``, or
        ``(n, |A|)`` given ``dfa_state`` (int ``(n,)``, one DFA state each)."""
        src = self.mapped_state(obs)
        if dfa_state is None:
            return self.q[src]
        q = np.asarray(dfa_state)
        if q.dtype.kind not in "iu" or q.shape != src.shape:
            raise ValueError(f"dfa_state: expected an int array of shape {src.shape}, got {q.dtype} {q.shape}")
        if q.size and (q.min() < 0 or q.max() >= self.q.shape[1]):
            raise ValueError(f"dfa_state: DFA states must lie in 0..{self.q.shape[1]}")
        return self.q[src, q]
