"""``python -m tapcore.accuracy``: the same as ``tapcore accuracy``."""

import sys

from .cli import main

sys.exit(main())
