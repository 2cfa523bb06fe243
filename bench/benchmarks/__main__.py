"""``python bench/benchmarks ARGS``: the same as ``tifs bench ARGS``."""

import sys

from tifs_vss.cli import main

sys.exit(main(["bench", *sys.argv[1:]]))
