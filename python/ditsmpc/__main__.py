"""``python -m ditsmpc``: see ``ditsmpc.cli``."""

import sys

from ditsmpc.cli import main

sys.exit(main())
