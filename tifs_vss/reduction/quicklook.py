"""``tifs quicklook <bag> --channels a,b,...``: any 8 channels as a strip chart, like the ground playback unit.

Report Section VIII: "a complete ground playback system ... an 8-channel Brush recorder, and a switching
system which allows any 8 of the 58 channels to be selected and played back on the strip chart in analog
form." Here any patch-panel signal (``tifs.q``, ``servo.elevator.position``), any ``/topic:field`` and any
FDR channel (``fdr:tifs.q``) of a bag, stacked on one time axis, each trace with its name and unit, to a PNG,
and to a window with ``--show`` when a display exists. Angles are shown in degrees, load factors in g.

matplotlib is imported when the chart is drawn: its backend (Agg, unless ``--show``) is chosen before pyplot
is imported.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

from ..io import bag

MAX_CHANNELS = 8


def display_unit(name: str, unit: str) -> tuple[float, str]:
    """``(factor, label)`` to show an SI signal the way flight-test engineers read it (deg, deg/s, g)."""
    field = name.split(":")[-1].split(".")[-1]
    if unit == "rad":
        return 180.0 / math.pi, "deg"
    if unit == "rad/s":
        return 180.0 / math.pi, "deg/s"
    if unit == "rad/s^2":
        return 180.0 / math.pi, "deg/s²"
    if unit == "rad s":
        return 180.0 / math.pi, "deg s"
    if unit == "1" and (field.startswith("n_") or field.startswith("e_n_")):
        return 1.0, "g"
    return 1.0, (unit or "–").replace("^2", "²")


def parse_channels(text: str | list[str]) -> list[str]:
    items = text if isinstance(text, list) else [text]
    names = [c.strip() for item in items for c in item.split(",") if c.strip()]
    if not names:
        raise ValueError("no channels given")
    if len(names) > MAX_CHANNELS:
        raise ValueError(f"{len(names)} channels: the strip chart has {MAX_CHANNELS} pens (Section VIII)")
    return names


def strip_chart(series: dict[str, bag.Series], channels: list[str], title: str, t0: float | None = None):
    """A matplotlib figure: one pen per channel, stacked, common time axis [s from ``t0``]."""
    import matplotlib.pyplot as plt

    n = len(channels)
    fig, axes = plt.subplots(n, 1, sharex=True, figsize=(11, 1.35 * n + 1.2), squeeze=False)
    starts = [s.t[0] for s in series.values() if len(s.t)]
    t0 = t0 if t0 is not None else (min(starts) if starts else 0.0)
    for ax, name in zip(axes[:, 0], channels, strict=True):
        s = series[name]
        factor, label = display_unit(name, s.unit)
        if len(s.t):
            ax.plot(s.t - t0, s.values * factor, lw=0.9, color="k")
        else:
            ax.text(0.5, 0.5, "no data in this bag", transform=ax.transAxes, ha="center", va="center", color="r")
        ax.set_ylabel(f"{name}\n[{label}]", rotation=0, ha="right", va="center", fontsize=8)
        ax.grid(True, lw=0.3)
        ax.tick_params(labelsize=7)
    axes[-1, 0].set_xlabel("time [s]")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig


def quicklook(bag_path, channels, output=None, *, start=None, end=None, show=False) -> Path | None:
    """Draw the strip chart of ``channels`` of a bag; write ``output`` (PNG) and/or show it."""
    import matplotlib

    if not show:
        matplotlib.use("Agg")
    reader = bag.BagReader(bag_path, progress=True)
    series = bag.read_signals(reader, channels, start=start, end=end)
    for problem in reader.problems:
        print(f"tifs quicklook: {problem}", file=sys.stderr)
    what = " · ".join(x for x in (reader.describe("scenario"), reader.describe("flight_condition")) if x)
    fig = strip_chart(series, channels, f"{reader.name}{' — ' + what if what else ''}  (quick look)")
    path = None
    if output is not None:
        path = Path(output)
        path.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=110)
    if show:
        import matplotlib.pyplot as plt

        plt.show()
    return path
