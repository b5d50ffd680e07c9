"""``python -m slidespline.viewer``: see :mod:`slidespline.viewer.launch`."""

import sys

from .launch import main

sys.exit(main())
