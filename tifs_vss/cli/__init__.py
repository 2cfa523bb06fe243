# PYTHON_ARGCOMPLETE_OK
"""The ``tifs`` command: one module per subcommand, named as the command, and the helpers they share.
Each has ``HELP``, ``add_arguments(parser)`` and ``run(args) -> int``; completion by argcomplete.

The scenario names are imported only when the shell asks for completions.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from importlib import metadata

import argcomplete

from ..core.contract.config import ConfigError
from ..io import dds_transport

# subcommand -> module, in the order a user meets them
SUBCOMMANDS: dict[str, str] = {
    "trim": "tifs_vss.cli.trim",
    "gains": "tifs_vss.cli.gains",
    "sim": "tifs_vss.cli.sim",
    "rig": "tifs_vss.cli.rig",
    "cockpit": "tifs_vss.cli.cockpit",
    "record": "tifs_vss.cli.record",
    "replay": "tifs_vss.cli.replay",
    "quicklook": "tifs_vss.cli.quicklook",
    "reduce": "tifs_vss.cli.reduce",
    "plan": "tifs_vss.cli.plan",
    "campaign": "tifs_vss.cli.campaign",
    "servo-box": "tifs_vss.cli.servo_box",
    "ground": "tifs_vss.cli.ground",
    "certs": "tifs_vss.cli.certs",
    "doctor": "tifs_vss.cli.doctor",
    "patch-panel": "tifs_vss.cli.patch_panel",
    "bench": "tifs_vss.cli.bench",
}


def _load(module_name: str):
    try:
        return importlib.import_module(module_name)
    except ModuleNotFoundError as exc:
        if exc.name == module_name:
            return None
        raise


def version() -> str:
    """The installed package's version (setup.py), as ``tifs --version`` prints it."""
    try:
        return metadata.version("tifs_vss")
    except metadata.PackageNotFoundError:  # run from a checkout that was never installed
        return "unknown (not installed)"


def _scenario_names(**_kwargs) -> list[str]:
    from ..core.sim import scenario

    return scenario.names()


def _complete_scenarios(p: argparse.ArgumentParser) -> None:
    """Let argcomplete offer the shipped scenario names (config/scenarios) for a ``--scenario`` option."""
    for action in p._actions:  # argparse has no public accessor for a parser's actions
        if "--scenario" in action.option_strings:
            action.completer = _scenario_names  # type: ignore[attr-defined]


def build_parser(only: str | None = None) -> tuple[argparse.ArgumentParser, dict[str, object]]:
    """The parser of every subcommand, or of ``only`` that one (its module alone is imported: start-up time)."""
    parser = argparse.ArgumentParser(
        prog="tifs",
        description="TIFS variable-stability system (AFFDL-TR-72-39): simulation, rig, data and planning tools.",
    )
    parser.add_argument("--version", action="version", version=f"tifs {version()}")
    sub = parser.add_subparsers(dest="command", metavar="<command>")
    modules: dict[str, object] = {}
    for name, module_name in SUBCOMMANDS.items():
        if only is not None and name != only:
            continue
        module = _load(module_name)
        modules[name] = module
        helptext = getattr(module, "HELP", None) if module else "(not available yet)"
        p = sub.add_parser(name, help=helptext, description=helptext)
        if module is not None:
            module.add_arguments(p)
            _complete_scenarios(p)
    return parser, modules


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    dds_transport.use_project_transport()  # before any participant: the rig's, the recorder's, its children's
    completing = "_ARGCOMPLETE" in os.environ
    parser, modules = build_parser(argv[0] if argv and argv[0] in SUBCOMMANDS and not completing else None)
    argcomplete.autocomplete(parser)  # returns at once unless the shell asks for completions
    args = parser.parse_args(argv)
    if not args.command:
        parser.print_help()
        return 2
    module = modules[args.command]
    if module is None:
        print(f"tifs {args.command}: not implemented yet in this version", file=sys.stderr)
        return 2
    try:
        return int(module.run(args) or 0)
    except ConfigError as exc:
        print(f"config error: {exc}", file=sys.stderr)
        return ConfigError.exit_status
    except KeyboardInterrupt:
        print(f"tifs {args.command}: interrupted", file=sys.stderr)
        return 130
