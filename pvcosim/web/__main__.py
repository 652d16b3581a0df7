"""``python -m pvcosim.web``: serve the dashboard of a run (see :mod:`pvcosim.web`)."""

import sys

from pvcosim.web import main

sys.exit(main())
