"""``python -m mpeg4fa``."""

import sys

from .cli import main

sys.exit(main())
