"""``python -m flexaero_sym``: the ``flexaero`` command line."""

import sys

from .cli import main

sys.exit(main())
