"""``python -m rotorgen``: the same as the ``rotorgen`` console script."""

import sys

try:
    from .cli import entry
except KeyboardInterrupt:  # Ctrl-C while starting: nothing computed, nothing written
    print("rotorgen: interrupted; nothing written", file=sys.stderr)
    sys.exit(130)

entry()
