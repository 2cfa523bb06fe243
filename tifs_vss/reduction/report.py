"""The report of ``tifs reduce <bag>...``: data reduction of recorded flights into HTML, PNG plots, JSON and CSV.

What the report's overnight reduction produced (Sections V, VI and VIII), from one bag or several side by
side, read without ROS: findings in words first (drift against the following-error limits, surfaces at a
limit, band powers compared), then time histories as Figures 5.1 to 5.7 with the surfaces beside them,
following-error statistics, spectra as Figures 6.2 to 6.12 with confidence bands, natural frequency and
damping, least-squares fits and harmonic analysis, and gust exceedances against Rice (Section 4.4.4). A figure
that would mean nothing is a dash with its reason. This module runs the parts: ``data`` (the flights), ``tables``,
``figures``, ``findings`` and ``html`` (the page).
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np

from ..io import bag
from .data import PSD_FIGURES, BagData, load_bag
from .figures import Figures, exceedance_figure, load_servos, psd_figure, time_history_figure
from .findings import findings
from .html import page
from .tables import (
    detect_inputs,
    drift_table,
    exceedance_rows,
    fit_table,
    following_limits,
    following_table,
    harmonic_table,
    mode_table,
    surface_table,
)

# -- the report ----------------------------------------------------------------------------------------


def reduce(bags: list[str | Path], output: str | Path, progress: bool = True, servo_config: str | None = None) -> Path:
    """Reduce one or more bags into ``output/`` (index.html, PNGs, data/*.csv, report.json). The surfaces' travel
    stops come from ``servo_config`` (a config/servos.yaml-style file), else the one a bag names in its custom
    data (``servo_config``, written by ``tifs sim``), else config/servos.yaml."""
    out = Path(output)
    out.mkdir(parents=True, exist_ok=True)
    datas, skipped = [], []
    for b in bags:  # a bag with nothing usable is left out, with the reason, if the others can be reduced
        try:
            datas.append(load_bag(b, progress))
        except bag.BagError as exc:
            skipped.append(str(exc))
            print(f"tifs reduce: {exc}", file=sys.stderr)
    if not datas:
        raise bag.BagError(skipped[0] if len(skipped) == 1 else "no bag can be reduced: " + " | ".join(skipped))
    labels = [d.label for d in datas]
    for i, d in enumerate(datas):  # labels must tell the bags apart
        if labels.count(d.label) > 1:
            d.label = f"{d.label} [{i + 1}]"
    figs = Figures(out)
    report: dict = {"generated": time.strftime("%Y-%m-%d %H:%M:%S"), "bags": [], "skipped": skipped}
    per_bag_figs: dict[str, list[dict]] = {}
    exceed: list[dict] = []
    limits = following_limits()
    for d in datas:
        d.servo_config = servo_config or d.servo_config
        servos = load_servos(d.servo_config)
        events = detect_inputs(d)
        entry = {
            "label": d.label,
            "path": str(d.path),
            "scenario": d.scenario,
            "flight_condition": d.condition,
            "topics": d.topics,
            "problems": d.problems,
            "engaged_s": None if d.engaged is None else [d.engaged[0] - d.t0, d.engaged[1] - d.t0],
            "disengage": None if d.disengage is None else {**d.disengage, "t_s": d.disengage["t"] - d.t0},
            "frame_rate_hz": d.fs,
            "record_counts": _record_counts(d),
            "inputs": events,
            "following": following_table(d),
            "modes": mode_table(d, events),
            "fits": fit_table(d),
            "harmonics": harmonic_table(d),
            "drift": drift_table(d, limits),
            "surfaces": surface_table(d, servos, "longitudinal") + surface_table(d, servos, "lateral"),
        }
        rows = exceedance_rows(d)
        exceed += rows
        entry["exceedances"] = rows
        report["bags"].append(entry)
        per_bag_figs[d.label] = [time_history_figure(figs, d, "longitudinal"), time_history_figure(figs, d, "lateral")]
    report["spectra"] = [f for spec in PSD_FIGURES if (f := psd_figure(figs, datas, spec)) is not None]
    ex_fig = exceedance_figure(figs, datas, exceed)
    report["figures"] = figs.items
    report["findings"] = findings(report)
    (out / "report.json").write_text(json.dumps(report, indent=1, default=_json_default))
    (out / "index.html").write_text(page(report, per_bag_figs, ex_fig))
    return out / "index.html"


def _record_counts(d: BagData) -> dict:
    raw = d.custom.get("tifs_record_counts")
    if not raw:
        return {}
    try:
        counts = json.loads(raw)
    except ValueError:
        return {}
    return {
        "received": sum(c.get("received", 0) for c in counts.values()),
        "written": sum(c.get("written", 0) for c in counts.values()),
        "dropped": sum(c.get("dropped", 0) for c in counts.values()),
    }


def _json_default(x):
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    return str(x)
