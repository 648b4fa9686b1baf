"""``python -m quadsmc``: the ``quadsmc`` command."""

import sys

from quadsmc.cli import main

sys.exit(main())
