"""``python -m squeal``: the ``squeal`` command."""

import sys

from .cli import main

sys.exit(main())
