"""``python -m kinegen``: the same command line as ``kinegen``."""

import sys

from .cli import main

sys.exit(main())
