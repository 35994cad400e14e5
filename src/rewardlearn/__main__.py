"""``python -m rewardlearn``: the same as the ``rewardlearn`` command."""

import sys

from rewardlearn.cli import main

sys.exit(main())
