"""``python -m pvcosim.cli``, as ``pvcosim``."""

import sys

from pvcosim.cli import main

sys.exit(main())
