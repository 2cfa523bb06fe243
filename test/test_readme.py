"""The README: its drawing of the graph is the generated one, its links resolve, its commands exist."""

from __future__ import annotations

import re

from conftest import ROOT

README = (ROOT / "README.md").read_text()


def _mermaid(text: str) -> str:
    m = re.search(r"```mermaid\n.*?```\n", text, re.S)
    assert m, "no mermaid block"
    return m.group(0)


def test_the_graph_drawing_is_the_generated_one():
    assert _mermaid(README) == _mermaid((ROOT / "docs/graph.md").read_text()), (
        "copy the mermaid block of docs/graph.md (`tifs rig --write-generated`) into README.md"
    )


def test_every_relative_link_resolves():
    links = re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", README)
    missing = [x for x in links if not x.startswith("http") and not (ROOT / x).exists()]
    assert links and missing == []


def test_no_placeholder_is_left():
    assert re.findall(r"\b[A-Z]+_(?:TABLE|MERMAID|SECTION)\b", README) == []


def test_the_make_targets_it_names_exist():
    makefile = (ROOT / "Makefile").read_text()
    for target in set(re.findall(r"(?<![\w])make ([a-z-]+)", README)):
        assert re.search(rf"^{target}:", makefile, re.M), target
