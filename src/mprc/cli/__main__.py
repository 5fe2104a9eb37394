"""``python -m mprc.cli``: the ``mprc`` command."""

import sys

from mprc.cli import main

sys.exit(main())
