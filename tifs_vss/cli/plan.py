"""``tifs plan``: can the TIFS simulate this aircraft, and over what envelope? (AFFDL-TR-72-39, III and IV)

The analysis is :mod:`tifs_vss.core.planner`; this module reads the inputs, writes the report (``plan.html``
with PNG figures, ``plan.json``) and prints a summary. Examples, the report's files and the exit statuses:
docs/planner.md.

matplotlib is imported where the figures are drawn, its backend (Agg) chosen first (0.4 s), and the campaign runner
(with the batch simulator, 0.1-0.25 s) only with ``--workers`` or ``--scheduler``: a plan that flies no Monte Carlo
on a cluster starts without it.
"""

from __future__ import annotations

import argparse
import html
import json
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np

from ..core import planner
from ..core.contract.config import ConfigError
from ..core.contract.units import DEG
from .trim import condition_from_args, parse_quantity

HELP = "capability planner: the envelope over which the TIFS can simulate a model aircraft (report III, IV)"

# the headline of each section in the printed summary: (section, item) pairs
HEADLINE = {
    "speed_and_alpha": ("alpha_min", "alpha_max", "ve_min", "ve_max", "ve_min_trim", "ve_max_trim", "ve_max_engage"),
    "flight_path": ("thrust_coefficient", "thrust_coefficient_model", "approach_throttle"),
    "trim_sideslip": ("required_side_force_slope", "beta_max", "beta_min", "beta_max_trim"),
    "crosswind": ("beta_max", "crosswind_max", "crosswind_with_margin", "mu_max", "model_bank_per_beta"),
    "mismatch_steady": (
        "delta_z_trim",
        "alpha_min",
        "alpha_max",
        "beta_max",
        "chi_m_max",
        "gamma_m_min",
        "gamma_m_max",
    ),
    "pull_up": ("tifs_alpha_limit", "gamma_m_max", "duration"),
    "level_turn": ("chi_m_max_sfs", "chi_m_max_dlf", "chi_m_max", "duration"),
    "abrupt": (
        "n_x_lower",
        "n_x_upper",
        "n_y_upper",
        "n_z_upper",
        "n_z_lower",
        "n_z_lower_envelope",
        "p_dot_lower",
        "q_dot_lower",
        "r_dot_lower",
    ),
    "cg_offset": ("largest_elevator_step", "largest_elevator_step_coincident"),
    "steady_roll": ("roll_rate_approx", "roll_rate", "roll_rate_trim"),
    "normal_acceleration": ("load_factor_min", "load_factor_max", "load_factor_min_trim", "load_factor_max_trim"),
    "structural": ("delta_y_upper", "delta_y_rate", "delta_z_lower", "delta_z_upper", "delta_z_rate"),
    "rice": ("sigma_rate_per_fps[dlf]", "n0[dlf]", "time_between[dlf][40]", "time_between[reference][60]"),
}


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--model", metavar="FILE", required=True, help="model aircraft file (e.g. models/bomber_table_3_1.yaml)"
    )
    p.add_argument("--condition", metavar="FILE", help="flight-condition file (config/conditions/*.yaml)")
    p.add_argument("--altitude", help="pressure altitude (default unit ft)")
    p.add_argument("--airspeed", help="airspeed (default unit kt)")
    p.add_argument("--airspeed-kind", choices=("tas", "eas", "cas", "ias"), help="kind of --airspeed (default tas)")
    p.add_argument("--gamma", help="flight-path angle (default unit deg)")
    p.add_argument("--gear", choices=("up", "down"), help="TIFS landing gear")
    p.add_argument("--fowler-flap", help="TIFS Fowler flap (default unit deg)")
    p.add_argument("--settings", metavar="FILE", default="planner.yaml", help="planner settings (config/planner.yaml)")
    p.add_argument("--mismatch-model", metavar="FILE", help="model for the velocity-mismatch sections (3.4, 4.5)")
    p.add_argument("--model-airspeed", help="the model's equivalent airspeed for Sections 3.4 and 4.5 (default kt)")
    p.add_argument("--sections", help=f"comma-separated subset of: {','.join(planner.SECTIONS)}")
    p.add_argument("--quick", action="store_true", help="the report's method only: no 6-DOF trim sweeps")
    p.add_argument("--monte-carlo", action="store_true", help="measure the exceedance rates with the batch simulator")
    p.add_argument("--verify", action="store_true", help="fly the batch simulator at each predicted edge and beyond")
    dask = p.add_mutually_exclusive_group()
    dask.add_argument(
        "--workers",
        type=int,
        metavar="K",
        help="--monte-carlo as the single runs of seeds seed..seed+N-1 and --verify's runs, on a Dask LocalCluster "
        "of K workers",
    )
    dask.add_argument(
        "--scheduler", metavar="ADDRESS", help="as --workers, on a running Dask scheduler (tcp://host:port)"
    )
    p.add_argument("-o", "--out", metavar="DIR", help="report directory (default: plan-<model>-<condition>)")
    p.add_argument("--no-report", action="store_true", help="do not write the HTML/PNG/JSON report")
    p.add_argument("--json", action="store_true", help="print the plan as JSON (SI and shown values) to stdout")


def inputs_from_args(args) -> planner.PlanInputs:
    """The plan's inputs from the command line (ConfigError, exit 2, on anything wrong)."""
    ns = argparse.Namespace(**vars(args))
    for name in ("alpha", "beta", "bank", "turn_rate", "load_factor"):
        setattr(ns, name, None)
    ns.coordinated_turn, ns.fix, ns.free = False, [], []
    condition = condition_from_args(ns)
    settings = planner.load_settings(args.settings)
    if args.model_airspeed is not None:
        v = parse_quantity(args.model_airspeed, "speed", "kt", "--model-airspeed")
        if not v > 0:
            raise ConfigError("<command line>", "--model-airspeed", args.model_airspeed, "a positive airspeed")
        settings = settings.replace(mismatch_model_airspeed=v)
    return planner.PlanInputs.load(args.model, condition, settings=settings, mismatch_model_file=args.mismatch_model)


def run(args) -> int:
    sections = None
    if args.sections:
        sections = [s.strip() for s in args.sections.split(",") if s.strip()]
        bad = [s for s in sections if s not in planner.SECTIONS]
        if bad:
            raise ConfigError("<command line>", "--sections", ",".join(bad), f"names among {list(planner.SECTIONS)}")
    _check_dask_args(args)
    inputs = inputs_from_args(args)
    quiet = args.json

    def progress(key):
        if not quiet:
            print(f"  computing {key} ...", file=sys.stderr, flush=True)

    report = planner.plan(inputs, sections=sections, with_trims=not args.quick, progress=progress)
    extras: dict[str, Any] = {}
    if args.monte_carlo or args.verify:
        extras.update(_simulate(inputs, report, args, quiet=quiet))
    doc = report.to_dict()
    doc.update(extras)
    if not args.no_report:
        out = Path(args.out or f"plan-{inputs.model.name}-{inputs.condition.name or 'condition'}")
        write_report(report, out, extras)
        if not quiet:
            print(f"report: {out / 'plan.html'} (figures in {out / 'figures'}, data in {out / 'plan.json'})")
    if args.json:
        json.dump(doc, sys.stdout, indent=1, allow_nan=False, default=_json_default)
        print()
    else:
        print(summary_text(report, extras))
    return 1 if report.errors else 0


def _json_default(x):
    if isinstance(x, (np.floating, np.integer)):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    raise TypeError(type(x).__name__)


def _check_dask_args(args) -> None:
    """--workers/--scheduler only with what flies the batch simulator, and in range (one line, exit 2)."""
    if args.workers is None and args.scheduler is None:
        return
    opt = "--workers" if args.workers is not None else "--scheduler"
    if not (args.monte_carlo or args.verify):
        raise ConfigError("<command line>", opt, args.workers or args.scheduler, "--monte-carlo or --verify with it")
    if args.workers is not None and not 1 <= args.workers <= 256:
        raise ConfigError("<command line>", "--workers", args.workers, "a number of workers in [1, 256]")
    if args.scheduler is not None:
        from .campaign_runner import check_scheduler

        check_scheduler(args.scheduler)


def _simulate(inputs, report, args, *, quiet: bool) -> dict[str, Any]:
    """Monte Carlo exceedance rates and the --verify runs: the batch simulator (tifs_vss.core.sim.batch), here or on
    a Dask cluster (--workers, --scheduler: :mod:`tifs_vss.cli.campaign_runner`)."""
    progress = None if quiet else _stderr
    if args.workers is None and args.scheduler is None:
        return _simulate_on(inputs, report, args, None, progress)
    from . import campaign_runner

    client, cluster = campaign_runner.connect(args.scheduler, args.workers or 1)
    try:
        return _simulate_on(inputs, report, args, campaign_runner.cluster_map(client), progress)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _simulate_on(inputs, report, args, runner, progress) -> dict[str, Any]:
    out: dict[str, Any] = {}
    if args.monte_carlo:
        out["monte_carlo"] = planner.monte_carlo(inputs, report, progress=progress, runner=runner)
    if args.verify:
        out["verify"] = planner.verify(inputs, report, progress=progress, runner=runner)
    return out


def _stderr(msg: str) -> None:
    print(f"  {msg}", file=sys.stderr, flush=True)


# ---------------------------------------------------------------------------------------------------------
# Text summary
# ---------------------------------------------------------------------------------------------------------
def fmt(value: float, digits: int = 4) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "--" if value is None or math.isnan(value) else ("inf" if value > 0 else "-inf")
    a = abs(value)
    if a != 0 and (a >= 1e6 or a < 1e-3):
        return f"{value:.3e}"
    return f"{value:.{digits}g}"


def summary_text(report: planner.PlanReport, extras: dict[str, Any] | None = None) -> str:
    s = report.summary
    lines = [
        f"TIFS capability plan: model {s['model']} at {s['condition']} "
        f"({s['equivalent_airspeed_kt']:.1f} KEAS, {s['altitude_ft']:.0f} ft, gamma {s['gamma_deg']:.1f} deg); "
        f"(W/S)/(W/S)_m = {s['wing_loading_ratio']:.4f}"
    ]
    for key, sec in report.sections.items():
        lines.append(f"\n{sec.title} [{sec.reference}]")
        if sec.error:
            lines.append(f"  NOT COMPUTED: {sec.error}")
            continue
        for ik in HEADLINE.get(key, ()):
            it = sec.items.get(ik)
            if it is None:
                continue
            lim = f"  <- {planner.limit_label(it.limit)}" if it.limit else ""
            lines.append(f"  {it.label:<66} {fmt(it.shown):>10} {it.unit:<7}{lim}")
    for name in ("monte_carlo", "verify"):
        if extras and name in extras:
            lines.append(f"\n{extras[name].get('title', name)}")
            for row in extras[name].get("summary", []):
                lines.append(f"  {row}")
    if report.warnings:
        lines.append("\nwarnings:")
        lines += [f"  {w}" for w in report.warnings]
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------------------------
# The HTML report and its figures
# ---------------------------------------------------------------------------------------------------------
def write_report(report: planner.PlanReport, out: Path, extras: dict[str, Any] | None = None) -> Path:
    """Write ``plan.html``, ``plan.json`` and ``figures/*.png`` under ``out``; returns the HTML path."""
    out.mkdir(parents=True, exist_ok=True)
    figs = out / "figures"
    figs.mkdir(exist_ok=True)
    figures = make_figures(report, figs, extras or {})
    doc = report.to_dict()
    doc.update(extras or {})
    (out / "plan.json").write_text(json.dumps(doc, indent=1, allow_nan=False, default=_json_default))
    page = render_html(report, {k: f"figures/{v.name}" for k, v in figures.items()}, extras or {})
    path = out / "plan.html"
    path.write_text(page)
    return path


def make_figures(report: planner.PlanReport, where: Path, extras: dict[str, Any]) -> dict[str, Path]:
    """The PNG figures of the sections computed: Figures 3.2, 3.3, 3.4 and 4.4 of the report redrawn for this
    plan, the structural-mode capability and the exceedance rates (one drawing function each, in _FIGURES)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    made: dict[str, Path] = {}
    for section, name, size, draw in _FIGURES:
        sec = report.sections.get(section)
        if sec is None or sec.error:
            continue
        fig, ax = plt.subplots(figsize=size)
        draw(ax, sec, report, extras)
        path = where / f"{name}.png"
        fig.tight_layout()
        fig.savefig(path, dpi=110)
        plt.close(fig)
        made[section] = path
    return made


def _lift_capability(ax, sa, report: planner.PlanReport, _extras) -> None:
    """Figure 3.2: C_L against alpha, the DLF lines every 5 deg, the limits and the simulation line."""
    ch = sa.data["figure_3_2"]
    for dz, line in ch["dlf_lines"].items():
        ax.plot(line["alpha_deg"], line["C_L"], color="0.75", lw=0.8)
        ax.annotate(f"{dz}", (line["alpha_deg"][-1], line["C_L"][-1]), fontsize=7, color="0.45")
    styles = {"stall": "tab:red", "buffet": "tab:purple", "aft_fuselage": "tab:brown", "min_speed": "tab:orange"}
    for name, b in ch["bounds"].items():
        ax.plot(b["alpha_deg"], b["C_L"], color=styles.get(name), lw=1.8, label=planner.limit_label(name))
    for dz in ("-35", "35"):
        line = ch["dlf_lines"][dz]
        ax.plot(line["alpha_deg"], line["C_L"], color="tab:blue", lw=1.8)
    ax.plot([], [], color="tab:blue", lw=1.8, label=planner.limit_label("dlf_operational"))
    ax.axhline(ch["max_speed_lift_coefficient"], color="tab:green", lw=1.5, label=planner.limit_label("max_speed"))
    rl = sa.data["report_line"]
    ax.plot(rl["alpha_deg"], rl["C_L"], "k--", lw=2, label="simulation line (report method)")
    tp = sa.data.get("trim_points", [])
    if tp:
        ax.plot([p["alpha_deg"] for p in tp], [p["C_L"] for p in tp], "ko", ms=3, label="6-DOF trims")
    for key in ("alpha_min", "alpha_max"):
        it = sa.items[key]
        cl = np.interp(it.shown, rl["alpha_deg"], rl["C_L"])
        ax.plot([it.shown], [cl], "k*", ms=12)
    ms = report.sections.get("mismatch_steady")
    if ms is not None and not ms.error:
        ax.axhline(ms["tifs_lift_coefficient"].value, color="k", lw=0.8, ls=":", label="C_L = W/(q-bar S) (3.4)")
    ax.set_xlim(-6, 14)
    ax.set_ylim(0.0, 1.4)
    ax.set(
        xlabel="alpha [deg]",
        ylabel="C_L (delta_e = 0)",
        title="Lift capability (Figure 3.2): DLF lines every 5 deg and the limits",
    )
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper left")


def _side_force(ax, ts, _report, _extras) -> None:
    """Figure 3.3: the trimmed side-force coefficient against beta, the SFS limits and the requirement (3.24)."""
    f3 = ts.data["figure_3_3"]
    b = f3["beta_deg"]
    for tag, color in (("trim_alpha", "tab:blue"), ("figure_alpha", "tab:gray")):
        d = f3[tag]
        lab = f"alpha = {d['alpha_deg']:.1f} deg"
        ax.plot(b, d["C_Y_max"], color=color, lw=1.8, label=f"SFS stall, {lab}")
        ax.plot(b, d["C_Y_min"], color=color, lw=1.8)
        ax.plot(b, d["C_Y_max_hinge"], color=color, lw=1, ls="--", label=f"SFS hinge-moment limit, {lab}")
        ax.plot(b, d["C_Y_min_hinge"], color=color, lw=1, ls="--")
        ax.plot(b, d["C_Y_sfs_zero"], color=color, lw=0.8, ls=":", label=f"delta_y = 0, {lab}")
    ax.plot(b, f3["required"], "k", lw=2, label="one-to-one requirement (3.24)")
    for key, ls in (("beta_max", "-"), ("beta_min", "-")):
        it = ts.items.get(key)
        if it is not None:
            ax.axvline(it.shown, color="tab:red", ls=ls, lw=1)
    ax.plot([], [], color="tab:red", lw=1, label="governing sideslip limit")
    ax.set(xlabel="beta [deg]", ylabel="C_Y,TRIM (C_l = C_n = 0)", title="Side-force capability (Figure 3.3)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)


def _flight_path(ax, fp, _report, _extras) -> None:
    """Figure 3.4: the TIFS's and the model's flight-path angle ranges against V_e, (3.23)."""
    colors = ["tab:blue", "tab:green", "tab:orange", "tab:purple"]
    model_drawn = False
    for curve, color in zip(fp.data["curves"], colors, strict=False):
        ve = [p["ve"] / planner.KT for p in curve["points"]]
        ax.plot(ve, [p["gamma_tifs_max"] / DEG for p in curve["points"]], color=color, label=f"TIFS, {curve['name']}")
        ax.plot(ve, [p["gamma_tifs_min"] / DEG for p in curve["points"]], color=color)
        if not model_drawn:
            ax.plot(ve, [p["gamma_model_max"] / DEG for p in curve["points"]], "k--", label="model, full throttle")
            ax.plot(ve, [p["gamma_model_min"] / DEG for p in curve["points"]], "k:", label="model, idle")
            model_drawn = True
    ap = fp.data["approach"]
    ax.plot([ap["ve"] / planner.KT], [ap["gamma"] / DEG], "r*", ms=12, label="approach point")
    ax.set(xlabel="V_e [kt]", ylabel="gamma [deg]", title="Vertical flight-path matching (Figure 3.4), (3.23)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)


def _normal_acceleration(ax, na, _report, _extras) -> None:
    """Figure 4.4: the load factor of one-to-one pull-ups against the DLF deflection, Section 4.4.3."""
    pts = na.data["points"]
    ax.plot([p["delta_z_deg"] for p in pts], [p["load_factor"] for p in pts], "k.-", label="one-to-one pull-ups")
    env = na.data["envelope"]
    ax.axhline(env["n_max"], color="tab:red", label="75 % envelope (derived)")
    ax.axhline(env["n_min"], color="tab:red")
    ax.axvline(35, color="tab:blue", label="DLF +-35 deg (3.14)")
    ax.axvline(-35, color="tab:blue")
    ax.set_xlim(-45, 45)
    ax.set(
        xlabel="delta_z [deg]", ylabel="n = -n_z [g]", title="Steady normal acceleration (Section 4.4.3, Figure 4.4)"
    )
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)


def _structural(ax, st, _report, _extras) -> None:
    """The acceleration capability against frequency, (4.26) and (4.27), with the Table 9.2 modes."""
    cap = st.data["capability"]
    f = cap["frequency_hz"]
    for sym, color in (("delta_z", "tab:blue"), ("delta_y", "tab:green")):
        ax.loglog(f, cap[f"{sym}_rate_design_load"], color=color, label=f"{sym}: design-load rate limit")
        ax.loglog(f, cap[f"{sym}_rate_no_load"], color=color, ls="--", label=f"{sym}: no-load rate limit")
        ax.axhline(cap[f"{sym}_deflection"], color=color, ls=":", lw=1)
    for row in st.tables["modes"]["rows"]:
        ax.axvline(row[1], color="0.6", lw=0.8)
        ax.annotate(
            row[0].split(":")[0],
            (row[1], 0.03),
            xycoords=("data", "axes fraction"),
            rotation=90,
            fontsize=6,
            color="0.4",
        )
    _log_axes(
        ax,
        "frequency [Hz]",
        "largest sinusoidal Delta n [g]",
        "Acceleration capability vs frequency (4.26), (4.27); Table 9.2 modes",
    )


def _log_axes(ax, xlabel: str, ylabel: str, title: str) -> None:
    """Labels, a grid on the major and minor ticks of a log axis, and the legend."""
    ax.set(xlabel=xlabel, ylabel=ylabel, title=title)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7)


def _rice(ax, rc, _report, extras: dict[str, Any]) -> None:
    """Control-rate exceedances in turbulence by Rice's formula (4.28), with the Monte Carlo rates if measured."""
    levels = np.linspace(1.0, 80.0, 160)
    for case, color in zip(rc.data["cases"], ("tab:blue", "tab:green", "tab:gray"), strict=False):
        sig, n0 = case["sigma"], case["n0"]
        rate = 2.0 * n0 * np.exp(-((levels * DEG) ** 2) / (2 * sig**2))
        ax.semilogy(levels, np.maximum(rate, 1e-12), color=color, label=f"Rice: {case['name']}")
    mc = extras.get("monte_carlo")
    if mc and mc.get("points"):
        for p in mc["points"]:
            if p["rate"] > 0:
                ax.errorbar(
                    [p["level_deg_s"]],
                    [p["rate"]],
                    yerr=[[p["rate"] - p["low"]], [p["high"] - p["rate"]]],
                    fmt="o",
                    color="k",
                    ms=4,
                )
        ax.plot([], [], "ko", label="Monte Carlo (batch simulator)")
    ax.set_ylim(1e-7, 10)
    _log_axes(
        ax,
        "|control rate| level [deg/s]",
        "exceedances per second, 2N",
        "Control-rate exceedances in turbulence (4.28)",
    )


# (section, PNG name, figure size [in], drawing function), in the report's order
_FIGURES = (
    ("speed_and_alpha", "lift_capability", (8.5, 6.5), _lift_capability),
    ("trim_sideslip", "side_force", (8.5, 6), _side_force),
    ("flight_path", "flight_path", (8.5, 5.5), _flight_path),
    ("normal_acceleration", "normal_acceleration", (7.5, 5.5), _normal_acceleration),
    ("structural", "structural", (8.5, 5.5), _structural),
    ("rice", "rice", (8, 5.5), _rice),
)


_CSS = """
body { font-family: sans-serif; max-width: 1100px; margin: 2em auto; color: #222; }
h1 { font-size: 1.5em; } h2 { font-size: 1.2em; border-bottom: 1px solid #ccc; margin-top: 2em; }
table { border-collapse: collapse; font-size: 0.85em; margin: 0.5em 0 1em; }
td, th { border: 1px solid #ddd; padding: 2px 6px; text-align: left; }
td.num { text-align: right; font-family: monospace; }
.ref { color: #666; font-size: 0.85em; } .err { color: #b00; } .note { color: #444; font-size: 0.9em; }
img { max-width: 100%; border: 1px solid #eee; }
"""


def render_html(report: planner.PlanReport, figures: dict[str, str], extras: dict[str, Any]) -> str:
    e = html.escape
    s = report.summary
    out = [
        "<!doctype html><html><head><meta charset='utf-8'><title>TIFS capability plan</title>",
        f"<style>{_CSS}</style></head><body>",
        f"<h1>TIFS capability plan: {e(s['model'])}</h1>",
        "<p>AFFDL-TR-72-39 Sections III and IV, computed by <code>tifs plan</code> "
        "(<code>tifs_vss/core/planner/</code>, docs/planner.md).</p>",
        "<table>",
    ]
    for k in (
        "model",
        "mismatch_model",
        "condition",
        "equivalent_airspeed_kt",
        "true_airspeed_kt",
        "altitude_ft",
        "gamma_deg",
        "configuration",
        "wing_loading_ratio",
        "methods",
        "files",
    ):
        v = s.get(k)
        out.append(f"<tr><th>{e(k)}</th><td>{e(fmt(v) if isinstance(v, float) else str(v))}</td></tr>")
    out.append("</table>")
    if report.warnings:
        out.append("<p class='err'>Warnings:</p><ul>" + "".join(f"<li>{e(w)}</li>" for w in report.warnings) + "</ul>")
    out.append(
        "<p class='note'>Two methods where they differ: <b>report method</b> (the report's simplifications: "
        "T_zW and C_L,delta_e neglected, the DLF alone matches the lift) and <b>6-DOF trims</b> (both airplanes "
        "trimmed by core/physics/trim.py at each point). An edge names the limit reached first.</p>"
    )
    for key, sec in report.sections.items():
        out.append(f"<h2 id='{e(key)}'>{e(sec.title)} <span class='ref'>[{e(sec.reference)}]</span></h2>")
        if sec.error:
            out.append(f"<p class='err'>Not computed: {e(sec.error)}</p>")
            continue
        if key in figures:
            out.append(f"<p><img src='{e(figures[key])}' alt='{e(sec.title)}'></p>")
        out.append("<table><tr><th>quantity</th><th>value</th><th>unit</th><th>limit reached</th><th>eq.</th></tr>")
        for it in sec.items.values():
            out.append(
                f"<tr><td>{e(it.label)}</td><td class='num'>{e(fmt(it.shown))}</td><td>{e(it.unit)}</td>"
                f"<td>{e(planner.limit_label(it.limit) if it.limit else '')}</td><td>{e(it.equation)}</td></tr>"
            )
        out.append("</table>")
        for tab in sec.tables.values():
            out.append(_table_html(tab))
        for n in sec.notes:
            out.append(f"<p class='note'>{e(n)}</p>")
        if key == "rice" and "monte_carlo" in extras:
            out.append(_extra_html(extras["monte_carlo"]))
    if "monte_carlo" in extras and "rice" not in report.sections:
        out.append(_extra_html(extras["monte_carlo"]))
    if "verify" in extras:
        out.append(_extra_html(extras["verify"]))
    out.append("</body></html>")
    return "\n".join(out)


def _table_html(tab: dict[str, Any]) -> str:
    e = html.escape
    rows = ["<table>", f"<caption>{e(str(tab.get('caption', '')))}</caption>"]
    rows.append("<tr>" + "".join(f"<th>{e(str(c))}</th>" for c in tab["columns"]) + "</tr>")
    for r in tab["rows"]:
        cells = []
        for v in r:
            if isinstance(v, (float, int, np.floating)) and not isinstance(v, bool):
                cells.append(f"<td class='num'>{e(fmt(float(v)))}</td>")
            else:
                cells.append(f"<td>{e(str(v))}</td>")
        rows.append("<tr>" + "".join(cells) + "</tr>")
    rows.append("</table>")
    return "\n".join(rows)


def _extra_html(block: dict[str, Any]) -> str:
    e = html.escape
    parts = [f"<h2>{e(block.get('title', ''))}</h2>"]
    if block.get("summary"):
        parts.append("<ul>" + "".join(f"<li>{e(line)}</li>" for line in block["summary"]) + "</ul>")
    for tab in block.get("tables", []):
        parts.append(_table_html(tab))
    for n in block.get("notes", []):
        parts.append(f"<p class='note'>{e(n)}</p>")
    return "\n".join(parts)
