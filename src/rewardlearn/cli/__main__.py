"""``python -m rewardlearn.cli``."""

import sys

from rewardlearn.cli import main

sys.exit(main())
