"""Record a method written in Python as a cadent run.

``Recorder(out, env, method, seed, config={...})`` collects one episode per
:meth:`Recorder.episode` call and, on :meth:`Recorder.close` (or leaving a
``with`` block without an exception), writes
``out/<env>/<method>/seed-<seed>.csv`` and its manifest
``seed-<seed>.json`` in the schema of ``cadent run``, atomically. The
manifest's ``external`` field names the recorder and holds ``config``, so
an external run is never mistaken for a built-in one; ``cadent plot out``
puts the method in summary.md (marked *external*), in the claims and the
figures beside the built-in methods.

Refused with ``ValueError``: a ``method`` that is a built-in method's name
(see :data:`cadent.METHODS`) or not a plain directory name, a ``config``
that is not JSON, an episode that breaks the CSV schema (a DFA state that
does not exist, ``success`` that disagrees with the final state being
accepting, a non-finite return, negative steps), and an existing run of the
same seed unless ``overwrite=True``.
"""

from __future__ import annotations

import json
import math
import operator
import os
from typing import Any, Mapping, Optional, Union

from . import _cadent
from .env import Overrides, _check_seed, format_overrides, kind_of

PathLike = Union[str, os.PathLike]


class Recorder:
    """One run (environment, method, seed) of a method written in Python.

    Args:
        out: the results directory (``cadent plot out`` reads it).
        env: a cadent name (``"dungeon_quest"``) or a Gymnasium id.
        method: the method's name (a directory name; not a built-in's).
        seed: the run's seed.
        config: the method's hyperparameters (anything JSON can hold),
            stored verbatim in the manifest.
        overrides, env_file: the environment the method ran in (recorded as
            the manifest's resolved configuration), as for ``CadentEnv``.
        teacher: the :class:`cadent.Teacher` the method read, if any.
        overwrite: replace an existing run of this seed.
    """

    def __init__(
        self,
        out: PathLike,
        env: str,
        method: str,
        seed: int,
        config: Optional[Mapping[str, Any]] = None,
        overrides: Overrides = None,
        env_file: Optional[PathLike] = None,
        teacher=None,
        overwrite: bool = False,
    ):
        if not isinstance(method, str):
            raise ValueError(f"method: expected a str, got {type(method).__name__}")
        seed = _check_seed(seed)
        if seed is None:
            raise ValueError("seed: expected an integer in [0, 2**64)")
        try:
            cfg = json.dumps({} if config is None else config, allow_nan=False, sort_keys=True)
        except (TypeError, ValueError) as e:
            raise ValueError(f"config: not expressible as JSON: {e}") from None
        self.env = env
        self.method = method
        self.seed = seed
        raw_teacher = None
        if teacher is not None:
            raw_teacher = getattr(teacher, "_raw", None)
            if not isinstance(raw_teacher, _cadent.RawTeacher):
                raise ValueError("teacher: expected a cadent.Teacher")
        self._raw = _cadent.RawRecorder(
            os.fspath(out), kind_of(env), method, seed, cfg, f"cadent.Recorder {_cadent.__version__}",
            format_overrides(overrides), None if env_file is None else os.fspath(env_file),
            raw_teacher, bool(overwrite),
        )
        self.csv_path, self.manifest_path = self._raw.paths()

    def episode(self, ret: float, steps: int, success: bool, final_dfa_state, intrinsic_return: float = 0.0) -> None:
        """Records one episode: its extrinsic return, its steps, whether it
        succeeded (ended in an accepting DFA state), the final DFA state (an
        index or a name) and the sum of the method's intrinsic terms."""
        try:
            ret = float(ret)
            intrinsic_return = float(intrinsic_return)
        except (TypeError, ValueError):
            raise ValueError("ret, intrinsic_return: expected numbers") from None
        for name, v in (("ret", ret), ("intrinsic_return", intrinsic_return)):
            if not math.isfinite(v):
                raise ValueError(f"{name}: {v} is not finite (episode {len(self)})")
        try:
            steps = operator.index(steps)
        except TypeError:
            raise ValueError(f"steps: expected an integer, got {steps!r}") from None
        if steps < 0:
            raise ValueError(f"steps: {steps} is negative (episode {len(self)})")
        if hasattr(final_dfa_state, "item") and not isinstance(final_dfa_state, str):
            final_dfa_state = final_dfa_state.item()
        if not isinstance(final_dfa_state, str):
            try:
                final_dfa_state = operator.index(final_dfa_state)
            except TypeError:
                raise ValueError(f"final_dfa_state: expected an index or a name, got {final_dfa_state!r}") from None
            if final_dfa_state < 0:
                raise ValueError(f"final_dfa_state: {final_dfa_state} is negative")
        self._raw.episode(ret, steps, bool(success), final_dfa_state, intrinsic_return)

    def __len__(self) -> int:
        return self._raw.__len__()

    @property
    def closed(self) -> bool:
        return self._raw.closed()

    def close(self):
        """Writes the run (nothing on a second call); returns the CSV path."""
        p = self._raw.close()
        return None if p is None else os.fspath(p)

    def __enter__(self) -> "Recorder":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            self.close()
        else:
            # An interrupted method leaves no partial run behind.
            self._raw.discard()
