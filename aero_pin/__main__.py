"""``python -m aero_pin``: the same as the ``aero-pin`` command."""

import os
import sys

try:
    from aero_pin.cli import main
except KeyboardInterrupt:  # Ctrl-C while the command line itself imports: one line, 130
    print("aero-pin: interrupted", file=sys.stderr)
    sys.stderr.flush()
    os._exit(130)

sys.exit(main())
