"""``python -m cosim run SCENARIO ...``"""

import sys

from cosim.cli import main

sys.exit(main())
