"""``python -m robokit`` is the ``robokit`` command."""

import sys

from robokit.cli import main

sys.exit(main())
