"""``tifs gains``: synthesize, show, compare and write model-following gain sets (AFFDL-TR-72-39 Sections V, VI).

``--synthesize`` trims the TIFS at the condition, linearizes it and computes the feedforward (eq. 2.34), the
gust compensation (6.3) and the feedback, and prints the closed-loop eigenvalues. Examples, options and exit
statuses: docs/model_following.md, `tifs gains`.
"""

from __future__ import annotations

import argparse
import json
import sys

from ..core.blocks import gain_set
from ..core.contract.config import ConfigError
from ..core.design import gain_synthesis as gs
from ..core.physics.trim import TrimError
from .trim import add_condition_arguments, condition_from_args, parse_quantity

HELP = "synthesize, show, compare or write model-following gain sets (feedforward, gust compensation, feedback)"


def add_arguments(p: argparse.ArgumentParser) -> None:
    what = p.add_mutually_exclusive_group(required=True)
    what.add_argument("--synthesize", action="store_true", help="synthesize a gain set at a flight condition")
    what.add_argument("--show", metavar="GAIN_FILE", help="print a gain file (config/gains/*.yaml)")
    add_condition_arguments(p, alpha_help="TIFS angle of attack (frees the direct-lift flap)")
    p.add_argument("--model", metavar="FILE", help="model aircraft: the TIFS trims to its angle of attack")
    p.add_argument("--aircraft", metavar="FILE", default="tifs.yaml", help="the plant (default: tifs.yaml)")
    p.add_argument("--tifs-airspeed", help="TIFS true airspeed for a velocity-mismatch simulation (Section 2.4)")
    p.add_argument("--equations", choices=("full", "small_angle"), default="full", help="plant equations of motion")
    p.add_argument(
        "--longitudinal-form", choices=gain_set.FORMS, default="lumped", help="longitudinal feedforward form"
    )
    p.add_argument("--lateral-form", choices=gain_set.FORMS, default="lumped", help="lateral feedforward form")
    p.add_argument(
        "--gusts", default=",".join(gain_set.DEFAULT_GUSTS), help="gust components to compensate, comma list"
    )
    p.add_argument(
        "--gust-controls",
        default=",".join(gain_set.DEFAULT_GUST_CONTROLS),
        help="controls that compensate the gust, comma list (default all but the throttle, as Table 5.3 Phase I/II)",
    )
    p.add_argument("--match-alpha", action="store_true", help="with --model: the TIFS trims at the model's alpha")
    p.add_argument(
        "--feedback",
        default="design",
        metavar="design|lqr|GAIN_FILE",
        help="design with the report's loop structure (default), full-state LQR, or copy a gain file's feedback",
    )
    p.add_argument("--no-density-feedforward", action="store_true", help="leave out the Delta h terms (eq. 5.7)")
    p.add_argument("--name", help="name of the synthesized gain set")
    p.add_argument("--compare", metavar="GAIN_FILE", help="print a published set beside the synthesized gains")
    p.add_argument("-o", "--out", dest="write", metavar="PATH", help="write the synthesized set as a gain file")
    p.add_argument("--write", dest="write", help=argparse.SUPPRESS)  # the option's earlier name
    p.add_argument("--json", action="store_true", help="print JSON (SI and report units) for machines")


def _names(text: str, allowed, flag: str) -> tuple[str, ...]:
    """A comma list of names from ``allowed``; ConfigError (exit 2) naming the first unknown one."""
    names = tuple(n.strip() for n in text.split(",") if n.strip())
    bad = [n for n in names if n not in allowed]
    if bad:
        raise ConfigError("<command line>", flag, bad[0], f"names from {sorted(allowed)}")
    return names


def _comparison_json(rows) -> list[dict]:
    out = []
    for r in rows:
        p, s = r.report()
        out.append(
            {
                "part": r.part,
                "control": r.control,
                "signal": r.signal,
                "unit": r.unit,
                "published": p,
                "synthesized": s,
                "ratio": r.ratio if r.published else None,
                "sign_agrees": r.sign_agrees if r.published else None,
                "source": r.source,
            }
        )
    return out


def _show(args) -> int:
    loaded = gain_set.load_gain_set(args.show)
    if args.json:
        print(json.dumps(gs.gain_set_json(loaded), indent=2, default=str))
    else:
        print(gs.format_gain_set(loaded))
    return 0


def _synthesize(args) -> int:
    condition = condition_from_args(args)
    tifs_airspeed = None
    if args.tifs_airspeed is not None:
        tifs_airspeed = parse_quantity(args.tifs_airspeed, "speed", "kt", "--tifs-airspeed")
        if not tifs_airspeed > 0:
            raise ConfigError("<command line>", "--tifs-airspeed", args.tifs_airspeed, "a positive airspeed")
    feedback = args.feedback if args.feedback in ("design", "lqr") else gain_set.load_gain_set(args.feedback)
    published = gain_set.load_gain_set(args.compare) if args.compare else None
    try:
        syn = gs.synthesize(
            condition,
            aircraft=args.aircraft,
            model=args.model,
            tifs_airspeed=tifs_airspeed,
            equations=args.equations,
            forms={"longitudinal": args.longitudinal_form, "lateral": args.lateral_form},
            gusts=_names(args.gusts, gain_set.GUST_SIGNALS, "--gusts"),
            gust_controls=_names(args.gust_controls, gain_set.CONTROLS, "--gust-controls"),
            match_alpha=args.match_alpha,
            feedback=feedback,
            density_feedforward=not args.no_density_feedforward,
            name=args.name,
        )
    except TrimError as exc:
        print(f"trim error: {exc}", file=sys.stderr)
        return 1
    except gain_set.SynthesisError as exc:
        print(f"synthesis error: {exc}", file=sys.stderr)
        return 2
    rows = gs.compare(published, syn.gains) if published else []
    written = None
    if args.write:
        header = (
            f"Synthesized by `tifs gains --synthesize` at {syn.plant_trim.condition.name or 'the condition'} "
            "(AFFDL-TR-72-39 eqs. 2.34, 6.3).\n"
            "Feedforward lumped as in Tables 5.1 and 5.3 (or the equations-of-motion form 5.2-5.4); units as written,\n"
            "converted to SI on load. Regenerate rather than edit."
        )
        written = gain_set.write_gain_set(syn.gains, args.write, header)
    cl = syn.closed_loop
    if args.json:
        out = gs.gain_set_json(syn.gains)
        out["trim"] = syn.plant_trim.to_dict()
        out["feedforward_solution"] = {"rank": syn.feedforward.rank, "condition": syn.feedforward.condition}
        out["closed_loop"] = {"stable": cl.stable, "states": list(cl.states), "modes": cl.modes()}
        out["feedback_method"] = syn.feedback_method
        out["warnings"] = syn.warnings
        if rows:
            out["comparison"] = _comparison_json(rows)
        if written:
            out["written"] = str(written)
        print(json.dumps(out, indent=2, default=str))
    else:
        print(gs.format_gain_set(syn.gains))
        print(f"  closed loop ({'stable' if cl.stable else 'UNSTABLE'}), error states {', '.join(cl.states)}:")
        for m in cl.modes():
            print(f"    {m['real']: .4g} {m['imag']:+.4g}j   omega_n {m['omega_n']:.4g} rad/s   zeta {m['zeta']:.3f}")
        if rows:
            print(f"  compared with {published.name} ({published.file}):")
            print("\n".join("    " + line for line in gs.format_comparison(rows).splitlines()))
        if written:
            print(f"  written: {written}")
    return 0 if cl.stable else 1


def run(args) -> int:
    try:
        return _show(args) if args.show else _synthesize(args)
    except ConfigError as exc:
        print(f"config error: {exc}", file=sys.stderr)
        return ConfigError.exit_status


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="tifs gains", description=HELP)
    add_arguments(p)
    return run(p.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
