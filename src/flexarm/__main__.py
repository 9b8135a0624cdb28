"""``python -m flexarm``: the same as the ``flexarm`` command."""

import sys

from .cli import main

sys.exit(main())
