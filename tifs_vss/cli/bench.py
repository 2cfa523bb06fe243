"""``tifs bench``: the performance benchmarks, which live in the source tree (the package ``bench/benchmarks/``),
not in the package; from a checkout this command runs them, elsewhere it says in one line where they are."""

from __future__ import annotations

import argparse
import importlib.util
import sys
from types import ModuleType

from ..core.contract.config import repo_root

HELP = "performance benchmarks: rig latency, lockstep speed, batch vs JSBSim, campaign, recorder, reduce, memory"
BENCHMARKS = repo_root() / "bench" / "benchmarks" / "__init__.py"
MODULE = "tifs_bench"  # the name the benchmarks are imported under


def benchmarks() -> ModuleType | None:
    """The checkout's ``bench/benchmarks/`` as a package (imported once), or None outside a checkout."""
    if MODULE in sys.modules:
        return sys.modules[MODULE]
    if not BENCHMARKS.is_file():
        return None
    spec = importlib.util.spec_from_file_location(
        MODULE, BENCHMARKS, submodule_search_locations=[str(BENCHMARKS.parent)]
    )
    module = importlib.util.module_from_spec(spec)
    sys.modules[MODULE] = module
    spec.loader.exec_module(module)
    return module


def add_arguments(p: argparse.ArgumentParser) -> None:
    module = benchmarks()
    if module is None:
        p.add_argument("args", nargs=argparse.REMAINDER, help=argparse.SUPPRESS)
    else:
        module.add_arguments(p)


def run(args: argparse.Namespace) -> int:
    module = benchmarks()
    if module is None:
        print(
            f"tifs bench: the benchmarks live in the source tree, bench/ of a checkout (no {BENCHMARKS})",
            file=sys.stderr,
        )
        return 2
    return int(module.run(args) or 0)
