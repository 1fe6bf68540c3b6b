"""``python -m experiments.sweep run FILE`` / ``summary OUT``."""

import sys

from experiments.sweep.cli import main

sys.exit(main())
