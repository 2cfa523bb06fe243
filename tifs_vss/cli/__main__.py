"""``python -m tifs_vss.cli``: the ``tifs`` command."""

import sys

from . import main

sys.exit(main())
