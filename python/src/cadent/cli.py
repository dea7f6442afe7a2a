"""The ``cadent`` command line, installed by ``pip install ./python`` as the
``cadent`` script and run by ``python -m cadent``: the same code as the
binary (``cargo run --release --``), through the extension module."""

from __future__ import annotations

import os
import sys
from typing import Optional, Sequence

from . import _cadent


def run(argv: Sequence[str]) -> int:
    """Runs ``cadent ARGV...`` in this process and returns its exit code
    (0 success, 2 bad input, 1 other failures); output goes to this
    process's stdout and stderr."""
    sys.stdout.flush()
    sys.stderr.flush()
    return _cadent.cli_main(["cadent", *map(os.fsdecode, argv)], False)


def main(argv: Optional[Sequence[str]] = None) -> int:
    """The console script: ``cadent ...`` with the process's arguments."""
    args = list(sys.argv[1:] if argv is None else argv)
    sys.stdout.flush()
    sys.stderr.flush()
    return _cadent.cli_main(["cadent", *map(os.fsdecode, args)], True)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
