"""``tifs bench``: the performance benchmarks, one module per family (bench/benchmarks/)."""

from .rig_latency import *  # noqa: F403
from .rig_latency import add_arguments, run  # noqa: F401
