"""``python -m tifs_vss.cli``: the ``tifs`` command."""

import sys

from . import main

if __name__ == "__main__":
    sys.exit(main())
