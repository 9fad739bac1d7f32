"""``python -m ompl_spc`` is the ``ompl-spc`` command line."""

import sys

from .app.cli import main

sys.exit(main())
