"""`tifs patch-panel`: print the patch-panel table (topics and every signal with its unit and source)."""

from __future__ import annotations

import argparse
import json

from ..core.contract import patch_panel
from ..rig.generated import markdown_topics

HELP = "print the VSS patch panel: topics, signals, units and source nodes"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--topics", action="store_true", help="only the topic table")
    p.add_argument("--format", choices=["markdown", "json"], default="markdown")
    p.add_argument("--filter", default="", help="only signals whose name starts with this")


def markdown_signals(panel: patch_panel.PatchPanel, prefix: str = "") -> str:
    rows = ["| signal | topic | field | unit | source |", "|---|---|---|---|---|"]
    for s in panel.signals.values():
        if s.name.startswith(prefix):
            rows.append(f"| `{s.name}` | `{s.topic}` | `{s.field}` | {s.unit} | {s.source} |")
    return "\n".join(rows)


def run(args: argparse.Namespace) -> int:
    panel = patch_panel.default()
    if args.format == "json":
        data = {"topics": [t.__dict__ for t in panel.topics.values()]}
        if not args.topics:
            data["signals"] = [s.__dict__ for s in panel.signals.values() if s.name.startswith(args.filter)]
        print(json.dumps(data, indent=1))
        return 0
    print(markdown_topics(panel))
    if not args.topics:
        print()
        print(markdown_signals(panel, args.filter))
    return 0
