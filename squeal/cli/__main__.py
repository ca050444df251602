"""``python -m squeal.cli``: the ``squeal`` command."""

import sys

from . import main

sys.exit(main())
