"""``python -m slidespline.cli``: the same as the ``slidespline`` command."""

import sys

from . import main

sys.exit(main())
