"""``python -m flexarm``: the same as the ``flexarm`` command."""

import sys

try:
    from .cli import console_main
except KeyboardInterrupt:  # Ctrl-C while the command is still being imported
    print("\nflexarm: interrupted", file=sys.stderr)
    sys.exit(130)
except Exception as exc:  # the same Ctrl-C, wrapped by Python (a class created by the import: interrupts.caused_by)
    from .interrupts import caused_by

    if not caused_by(exc):
        raise
    print("\nflexarm: interrupted", file=sys.stderr)
    sys.exit(130)

sys.exit(console_main())
