"""``tifs trim``: trim the TIFS or a model aircraft and print the trim and the dimensional derivatives.

Examples::

    tifs trim --condition conditions/section_3_3_190kt_sea_level.yaml
    tifs trim --model models/bomber_table_3_1.yaml --altitude 0ft --airspeed 190kt --airspeed-kind eas
    tifs trim --condition conditions/landing_approach_island.yaml --json
    tifs trim --altitude 10000ft --airspeed 135kt --airspeed-kind ias --fowler-flap 30deg --fix direct_lift_flap=17deg

Flags override the condition file. Values take a unit (``5000ft``, ``190kt``, ``-3deg``, ``2deg/s``); bare numbers
use ft, kt and deg. Exit status: 0 trimmed, 1 no converged trim, 2 bad input (one line naming what is wrong).
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys

from ..core.contract import units
from ..core.contract.config import ConfigError
from ..core.physics.aircraft import load_aircraft
from ..core.physics.linearize import linearize
from ..core.physics.trim import AIRSPEED_KINDS, FlightCondition, TrimError, load_condition, trim

HELP = "trim the TIFS or a model aircraft at a flight condition; print the trim and the dimensional derivatives"

_QUANTITY = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*([A-Za-z/^%0-9 ]*)\s*$")


def parse_quantity(text: str, dimension: str, default_unit: str, what: str) -> float:
    """``"5000ft"`` -> SI. Raises ConfigError (exit 2) on a bad number or unit."""
    m = _QUANTITY.match(str(text))
    if not m:
        raise ConfigError("<command line>", what, text, f"a number with an optional {dimension} unit")
    value, unit = float(m.group(1)), (m.group(2).strip() or default_unit)
    try:
        dim = units.dimension(unit)
    except KeyError:
        raise ConfigError("<command line>", what, text, f"a known {dimension} unit") from None
    if dim != dimension:
        raise ConfigError("<command line>", what, text, f"a {dimension} unit, not {dim}")
    return units.to_si(value, unit)


def add_condition_arguments(p: argparse.ArgumentParser, *, alpha_help: str) -> None:
    """The flight-condition flags shared by `tifs trim` and `tifs gains` (read by :func:`condition_from_args`)."""
    p.add_argument("--condition", metavar="FILE", help="flight-condition file (config/conditions/*.yaml)")
    p.add_argument("--altitude", help="pressure altitude (default unit ft)")
    p.add_argument("--airspeed", help="airspeed (default unit kt)")
    p.add_argument("--airspeed-kind", choices=AIRSPEED_KINDS, help="tas, eas, cas or ias (default tas)")
    p.add_argument("--gamma", help="flight-path angle (default unit deg)")
    p.add_argument("--alpha", help=alpha_help)
    p.add_argument("--beta", help="sideslip (steady sideslip)")
    p.add_argument("--bank", help="bank angle phi")
    p.add_argument("--turn-rate", help="heading rate (default unit deg/s)")
    p.add_argument("--coordinated-turn", action="store_true", help="coordinated turn at --bank (turn rate solved)")
    p.add_argument("--load-factor", type=float, help="pull-up normal load factor [g]")
    p.add_argument("--gear", choices=("up", "down"), help="landing gear")
    p.add_argument("--fowler-flap", help="Fowler flap deflection (default unit deg)")
    p.add_argument(
        "--fix", action="append", default=[], metavar="CONTROL=VALUE", help="hold a control, e.g. direct_lift_flap=9deg"
    )
    p.add_argument("--free", action="append", default=[], metavar="CONTROL", help="release a control the file fixes")


def add_arguments(p: argparse.ArgumentParser) -> None:
    which = p.add_mutually_exclusive_group()
    which.add_argument("--model", metavar="FILE", help="model aircraft file (e.g. models/bomber_table_3_1.yaml)")
    which.add_argument("--aircraft", metavar="FILE", default="tifs.yaml", help="aircraft file (default: tifs.yaml)")
    add_condition_arguments(p, alpha_help="angle of attack to trim at (frees the direct-lift flap, or the airspeed)")
    p.add_argument("--equations", choices=("full", "small_angle"), default="full", help="equations of motion")
    p.add_argument("--json", action="store_true", help="print JSON (SI) for machines")
    p.add_argument("--no-derivatives", action="store_true", help="trim only")


def condition_from_args(args) -> FlightCondition:
    """The flight condition of the file (if any) with the flags applied."""
    if args.condition:
        cond = load_condition(args.condition)
    else:
        if args.altitude is None or args.airspeed is None:
            raise ConfigError("<command line>", "--condition", None, "a condition file or --altitude and --airspeed")
        cond = FlightCondition(altitude=0.0, airspeed=1.0)
    kw = {}
    if args.altitude is not None:
        kw["altitude"] = parse_quantity(args.altitude, "length", "ft", "--altitude")
    if args.airspeed is not None:
        kw["airspeed"] = parse_quantity(args.airspeed, "speed", "kt", "--airspeed")
        if not kw["airspeed"] > 0:
            raise ConfigError("<command line>", "--airspeed", args.airspeed, "a positive airspeed")
    if args.airspeed_kind:
        kw["airspeed_kind"] = args.airspeed_kind
    for flag, key in (("gamma", "gamma"), ("alpha", "alpha"), ("beta", "beta"), ("bank", "bank")):
        v = getattr(args, flag)
        if v is not None:
            kw[key] = parse_quantity(v, "angle", "deg", f"--{flag}")
    if args.turn_rate is not None:
        kw["turn_rate"] = parse_quantity(args.turn_rate, "angular_rate", "deg/s", "--turn-rate")
    if args.coordinated_turn:
        kw["coordinated_turn"] = True
    if args.load_factor is not None:
        if not math.isfinite(args.load_factor):
            raise ConfigError("<command line>", "--load-factor", args.load_factor, "a finite load factor")
        kw["load_factor"] = args.load_factor
    configuration = dict(cond.configuration)
    if args.gear:
        configuration["gear"] = 1.0 if args.gear == "down" else 0.0
    if args.fowler_flap is not None:
        configuration["fowler_flap"] = parse_quantity(args.fowler_flap, "angle", "deg", "--fowler-flap")
    fixed = dict(cond.fixed)
    for item in args.fix:
        if "=" not in item:
            raise ConfigError("<command line>", "--fix", item, "CONTROL=VALUE, e.g. direct_lift_flap=9deg")
        name, value = item.split("=", 1)
        fixed[name.strip()] = parse_quantity(value, "angle", "deg", f"--fix {name}")
    for name in args.free:
        fixed.pop(name, None)
    kw["configuration"] = configuration
    kw["fixed"] = fixed
    return cond.replace(**kw)


def _fmt_derivatives(d: dict, names: list[str]) -> list[str]:
    lines = []
    for n in names:
        if n in d:
            lines.append(f"    {n:<18} {d[n]: .6g}")
    return lines


def derivative_names(aircraft) -> tuple[list[str], list[str]]:
    """The longitudinal and lateral dimensional derivatives worth printing for ``aircraft``."""
    sym = {c: aircraft.symbol(c) for c in aircraft.control_names}
    lon_controls = [sym[c] for c in ("elevator", "throttle", "direct_lift_flap", "flap") if c in sym] + ["T"]
    lat_controls = [sym[c] for c in ("aileron", "rudder", "side_force_surface") if c in sym]
    lon = []
    for f in ("D", "Z", "M"):
        lon += [f"{f}_{v}" for v in ("V", "alpha", "alpha_dot", "q", "h")] + [f"{f}_{c}" for c in lon_controls]
    lat = []
    for f in ("Y", "L", "N", "Lp", "Np"):
        lat += [f"{f}_{v}" for v in ("beta", "beta_dot", "p", "r")] + [f"{f}_{c}" for c in lat_controls]
    return lon, lat


def run(args) -> int:
    try:
        aircraft = load_aircraft(args.model or args.aircraft)
        cond = condition_from_args(args)
        result = trim(aircraft, cond, equations=args.equations)
    except ConfigError as exc:
        print(f"config error: {exc}", file=sys.stderr)
        return ConfigError.exit_status
    except TrimError as exc:
        print(f"trim error: {exc}", file=sys.stderr)
        return 2
    lin = None if (args.no_derivatives or not result.converged) else linearize(result)
    if args.json:
        out = result.to_dict()
        if lin is not None:
            out["derivatives"] = lin.derivatives
            out["linear_model"] = lin.to_dict()
        print(json.dumps(out, indent=2, default=_json_default))
        return 0 if result.converged else 1
    d = result.to_dict()
    ru = d["report_units"]
    c = result.condition
    print(f"trim of {aircraft.name} ({aircraft.file}), equations: {args.equations}")
    print(
        f"  condition {c.name or '(flags)'}: h_p {c.altitude / units.FT:.0f} ft, {c.airspeed_kind.upper()} "
        f"{c.airspeed / units.KT:.2f} kt, gamma {c.gamma / units.DEG:.2f} deg"
    )
    print(
        f"  converged: {result.converged} (residual {result.residual_norm:.2e}); solved for {', '.join(result.solved)}"
    )
    for w in result.warnings:
        print(f"  warning: {w}")
    o = result.outputs
    print("  state:")
    print(
        f"    alpha {ru['alpha_deg']:.4f} deg   beta {ru['beta_deg']:.4f} deg   theta {ru['theta_deg']:.4f} deg   "
        f"phi {ru['phi_deg']:.4f} deg   gamma {ru['gamma_deg']:.4f} deg"
    )
    print(
        f"    TAS {ru['tas_kt']:.2f} kt ({o['airspeed']:.3f} m/s)   EAS {ru['eas_kt']:.2f} kt   Mach {o['mach']:.4f}   "
        f"q-bar {ru['qbar_psf']:.2f} psf ({o['dynamic_pressure']:.1f} Pa)"
    )
    print(f"    thrust {ru['thrust_lb']:.1f} lb ({result.thrust:.1f} N)   n_z {o['n_z']:.4f} g")
    print("  controls:")
    for name, v in result.controls.items():
        spec = aircraft.controls[name]
        unit = "" if spec.unit == "1" else spec.unit  # the gear: 0 up, 1 down
        print(f"    {name:<20} {ru['controls'][name]: .4f} {unit:<4} ({v: .6f} SI)  [{spec.symbol}]")
    print("  coefficients: " + "  ".join(f"{k} {v: .5f}" for k, v in result.coefficients.items() if k != "T"))
    if lin is not None:
        lon, lat = derivative_names(aircraft)
        print("  dimensional derivatives (SI: per rad, per m/s, per rad/s, per m, per N):")
        print("   longitudinal")
        print("\n".join(_fmt_derivatives(lin.derivatives, lon)))
        print("   lateral-directional")
        print("\n".join(_fmt_derivatives(lin.derivatives, lat)))
        for label, sub in (("longitudinal", lin.longitudinal()), ("lateral", lin.lateral())):
            print(f"  F ({label}: {', '.join(sub.states)}); G columns: {', '.join(sub.controls)}")
            for i, row in enumerate(sub.F):
                g = "  ".join(f"{x: .5g}" for x in sub.G[i])
                print(f"    {sub.states[i]:<6}" + "  ".join(f"{x: .5g}" for x in row) + "   |  " + g)
        ev = lin.eigenvalues()
        print("  eigenvalues of the full F: " + ", ".join(f"{z.real:.4g}{z.imag:+.4g}j" for z in ev))
    return 0 if result.converged else 1


def _json_default(x):
    try:
        return float(x)
    except (TypeError, ValueError):
        return str(x)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="tifs trim", description=HELP)
    add_arguments(p)
    return run(p.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
