"""``python -m cadent ...``: the ``cadent`` command line (see :mod:`cadent.cli`)."""

import sys

from .cli import main

sys.exit(main())
