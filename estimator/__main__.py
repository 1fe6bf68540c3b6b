"""``python -m estimator``: see :mod:`estimator.cli`."""

import sys

from estimator.cli import main

sys.exit(main())
