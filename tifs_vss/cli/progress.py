"""Progress on stderr for the ``tifs`` tools, on tqdm: one bar per long job, silent when stderr is no terminal.

A reporter counts bytes (a bag), frames (a simulation), sections (the planner) or steps (a reduction, the
benchmarks), and prints the lines a tool has to say on the way (``note``) above its bar; ``--progress on`` forces
it. Use and design notes: docs/architecture.md.
"""

from __future__ import annotations

import argparse
import sys
from typing import TextIO

from tqdm import tqdm

CHOICES = ("auto", "on", "off")


def add_argument(p: argparse.ArgumentParser) -> None:
    """The tools' common option: ``--progress auto|on|off`` (auto: only when stderr is a terminal)."""
    p.add_argument("--progress", choices=CHOICES, default="auto", help="progress bar on stderr (default: %(default)s)")


def wanted(choice: str | bool | None = "auto", stream: TextIO | None = None) -> bool:
    """Whether to show progress: ``on``/True always, ``off``/False never, ``auto``/None when ``stream``
    (stderr by default) is a terminal."""
    if choice in ("on", True):
        return True
    if choice in ("off", False):
        return False
    stream = stream or sys.stderr
    return bool(getattr(stream, "isatty", lambda: False)())


class Progress:
    """One bar on stderr (tqdm), or nothing: every method is a no-op when it is not shown.

    ``total`` counts ``unit`` (``"B"`` is shown as kB, MB, ...); ``None`` for a job of unknown length (a
    counter). ``show`` is a :func:`wanted` choice. The bar is left on the terminal when it closes, so the
    user sees what took how long.
    """

    def __init__(
        self,
        desc: str,
        total: float | None = None,
        *,
        unit: str = "it",
        show: str | bool | None = "auto",
        stream: TextIO | None = None,
        leave: bool = True,
    ):
        self.stream = stream or sys.stderr
        self.shown = wanted(show, self.stream)
        scale = unit == "B"
        self._bar = (
            tqdm(
                total=total,
                desc=desc,
                unit=unit,
                unit_scale=scale,
                unit_divisor=1024 if scale else 1000,
                file=self.stream,
                leave=leave,
                dynamic_ncols=True,
                mininterval=0.2,
            )
            if self.shown
            else None
        )

    def to(self, done: float, total: float | None = None) -> None:
        """Set the position (a callback for work that reports how far it is: bytes read, frames flown)."""
        if self._bar is None:
            return
        if total is not None and total != self._bar.total:
            self._bar.total = total
        self._bar.update(done - self._bar.n)

    def step(self, what: str | None = None, n: float = 1) -> None:
        """Count ``n`` units done so far and show ``what`` is being done now (the next phase's name)."""
        if self._bar is None:
            return
        if what is not None:
            self._bar.set_postfix_str(what, refresh=False)
        self._bar.update(n)

    def doing(self, what: str) -> None:
        """Show what is being done now, without counting."""
        if self._bar is not None:
            self._bar.set_postfix_str(what)

    def note(self, text: str) -> None:
        """A line above the bar (a finding on the way, a phase's result)."""
        if self._bar is not None:
            self._bar.write(text, file=self.stream)

    def close(self, complete: bool = True) -> None:
        """Close the bar; ``complete`` fills it (the job is done), else it stays where the job stopped."""
        if self._bar is not None:
            if complete and self._bar.total is not None and self._bar.n < self._bar.total:
                self._bar.update(self._bar.total - self._bar.n)
            self._bar.close()
            self._bar = None

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, exc_type, *exc) -> None:
        self.close(complete=exc_type is None)
