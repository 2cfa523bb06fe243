"""``tifs doctor``: the pre-flight check of the VSS graph, each failure shown with its fix.

Static checks (files only): every configuration loads through its own loader, every parameter is declared and
in range, and the safety trip covers every servo and structural limit (Table 4.1; eqs. (3.14) to (3.19), (3.22),
(4.19)). Graph checks (rclpy introspection, no message sent): every node active, QoS compatible on every
patch-panel link, type hashes alike, one publisher per topic, one clock mode. ``tifs rig`` runs both before it
engages; the command is :mod:`tifs_vss.cli.doctor`. The checks, their fixes and exit statuses:
docs/reliability.md, section 3.

Late imports, for start-up time (``tifs --help`` loads every command): rclpy (the node classes and framework, QoS
and parameter services, 0.2 s) and gain synthesis, where a check needs them.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from ..core.blocks import feel, gust_estimator, safety_config, sensors, servo, turbulence
from ..core.contract import patch_panel as pp
from ..core.contract import signals
from ..core.contract.config import ConfigError, load_yaml
from ..core.physics import trim
from ..core.physics.aircraft import load_aircraft
from ..io.definitions import type_hash

PASS, WARN, FAIL = "pass", "warn", "fail"


@dataclass(frozen=True)
class Finding:
    """One check's result: ``status`` pass, warn or fail; ``fix`` says what to do about a warn or fail."""

    check: str
    status: str
    detail: str
    fix: str = ""

    @property
    def failed(self) -> bool:
        return self.status == FAIL


def _ok(check: str, detail: str) -> Finding:
    return Finding(check, PASS, detail)


# ----------------------------------------------------------------------------------------------------------
# Static checks
# ----------------------------------------------------------------------------------------------------------
def node_parameters(desc: Any, extra: Mapping[str, Mapping[str, Any]] | None = None) -> dict[str, dict[str, Any]]:
    """The parameters each node of the rig starts with: nodes.yaml (``/**`` then its own section), the rig
    description, then ``extra`` (``--param``), as the node's command line layers them."""
    file = load_yaml(desc.parameters_file)
    out: dict[str, dict[str, Any]] = {}
    for n in desc.nodes:
        params: dict[str, Any] = {}
        for key in ("/**", n.name, f"/{n.name}"):
            section = file.get(key) or {}
            params.update((section.get("ros__parameters") or {}) if isinstance(section, dict) else {})
        params.update(n.parameters)
        params.update((extra or {}).get(n.name, {}))
        out[n.name] = params
    return out


def check_parameters(desc: Any, params: Mapping[str, Mapping[str, Any]], *, where: str) -> list[Finding]:
    """Every parameter is declared by its node and in range; the cross-parameter rules hold."""
    from ..nodes.container import node_class

    out = []
    for n in desc.nodes:
        cls = node_class(n.executable)
        if cls is None:
            out.append(Finding("parameters", FAIL, f"{n.name}: no node class for {n.executable!r}", "install tifs_vss"))
            continue
        specs = {s.name: s for s in cls.all_parameters()}
        for name, value in params.get(n.name, {}).items():
            if name in ("use_sim_time",):
                continue
            spec = specs.get(name)
            if spec is None:
                close = sorted(specs, key=lambda s: _distance(s, name))[:3]
                out.append(
                    Finding(
                        "parameters",
                        FAIL,
                        f"{n.name}: {name!r} ({where}) is not a parameter of {n.executable}; ROS would ignore it",
                        f"spell it as one of {close} (`ros2 run tifs_vss {n.executable} --help` lists them)",
                    )
                )
                continue
            reason = spec.check(value)
            if reason:
                out.append(
                    Finding(
                        "parameters",
                        FAIL,
                        f"{n.name}: {name} = {value!r} ({where}), expected {reason}",
                        f"set {n.name} {name} to {reason}",
                    )
                )
        merged = {s.name: s.default for s in cls.all_parameters()}
        merged.update({k: v for k, v in params.get(n.name, {}).items() if k in specs})
        if (
            "frame_watchdog" in merged
            and merged.get("clock_mode") == "lockstep"
            and not merged["frame_watchdog"] > merged["stall_timeout"]
        ):
            out.append(
                Finding(
                    "parameters",
                    FAIL,
                    f"{n.name}: frame_watchdog {merged['frame_watchdog']} s is not longer than stall_timeout "
                    f"{merged['stall_timeout']} s (lockstep)",
                    "make frame_watchdog longer than stall_timeout, so that a lost input is named before it",
                )
            )
    if not any(f.failed for f in out):
        out.append(_ok("parameters", f"every parameter declared and in range ({where})"))
    return out


def _distance(a: str, b: str) -> int:
    from ..nodes.framework import edit_distance

    return edit_distance(a, b)


def config_files(params: Mapping[str, Mapping[str, Any]], scenario: Any) -> list[tuple[str, str, Any]]:
    """(check name, file, loader) for every configuration file the graph's nodes read."""
    from ..core.blocks.gain_set import load_gain_set

    def p(node: str, name: str, default: str) -> str:
        return str(params.get(node, {}).get(name, default))

    tifs = p("airframe", "tifs_config", "tifs.yaml")
    files: list[tuple[str, str, Any]] = [
        ("patch panel", "patch_panel.yaml", lambda f: pp.load(f)),
        ("aircraft (TIFS)", tifs, load_aircraft),
        ("model", str(scenario.model_file), load_aircraft),
        ("flight condition", str(scenario.condition_file), trim.load_condition),
        ("servos", p("servo_emulator", "servo_config", "servos.yaml"), servo.load_config),
        ("feel system", p("feel_system", "feel_config", "feel.yaml"), feel.load_config),
        ("safety trip", p("safety_trip", "safety_config", "safety.yaml"), safety_config.load_config),
        ("air-data sensors", p("airframe", "sensors_config", "sensors.yaml"), sensors.load_sensor_settings),
        (
            "gust estimator",
            p("gust_estimator", "gust_estimator_config", "gust_estimator.yaml"),
            lambda f: gust_estimator.load_gust_estimator_settings(
                f, p("gust_estimator", "sensors_config", "sensors.yaml")
            ),
        ),
        (
            "turbulence",
            p("airframe", "turbulence_config", "turbulence.yaml"),
            lambda f: [
                turbulence.TurbulenceSource.from_config(s, f, overrides=scenario.turbulence_overrides(s), seed=[0, 0])
                for s in ("natural", "canned")
            ],
        ),
    ]
    gains = p("model_following", "gains", "")
    if gains:
        files.append(("gains", gains if gains.endswith(".yaml") else f"gains/{gains}.yaml", load_gain_set))
    return files


def check_configs(params: Mapping[str, Mapping[str, Any]], scenario: Any) -> list[Finding]:
    out = []
    for what, file, loader in config_files(params, scenario):
        try:
            loader(file)
        except ConfigError as exc:
            out.append(Finding("config", FAIL, str(exc), f"correct {exc.key or 'the file'} in {exc.file}"))
        except (OSError, ValueError, KeyError, TypeError) as exc:
            out.append(Finding("config", FAIL, f"{file}: {type(exc).__name__}: {exc}", f"correct {file}"))
        else:
            out.append(_ok("config", f"{what}: {file}"))
    return out


def check_safety_coverage(safety_file: str, desc: Any) -> list[Finding]:
    """The safety-trip configuration covers every servo, every structural limit, every input and every node."""
    try:
        cfg = safety_config.load_config(safety_file)
    except ConfigError as exc:
        return [Finding("safety coverage", FAIL, str(exc), f"correct {exc.key} in {exc.file}")]
    out: list[Finding] = []
    f = cfg.file

    def need(builtin: str, covers: str) -> None:
        if not cfg.builtin.get(builtin, {}).get("enabled", False):
            out.append(
                Finding(
                    "safety coverage",
                    FAIL,
                    f"{covers}: built-in monitor {builtin} is switched off",
                    f"set builtin.{builtin}.enabled: true in {f}",
                )
            )

    need("command_travel", f"travel of every servo channel ({', '.join(signals.SERVO_CHANNELS)}), Table 4.1")
    need("command_hinge_moment", "hinge-moment deflection limit of every hydraulic servo, Table 4.1")
    need("servo_failure", "failure of any servo (stuck, hardover, float, hydraulics, slow)")
    need("servo_link", "servos not obeying the VSS while engaged (heartbeat lost)")
    structural = {
        "dlf_operational": "direct-lift-flap operational limit, eq. (3.14)",
        "stall": "stall, eq. (3.15)",
        "buffet": "high-speed buffet, eq. (3.16)",
        "aft_fuselage": "aft-fuselage structural limit, eq. (3.17)",
        "max_speed": "maximum speed, eq. (3.18)",
        "fowler_flap": "Fowler-flap placard, eq. (3.19)",
        "vertical_tail": "vertical-tail load ellipse, eq. (4.19)",
        "load_factor": "75 % load-factor envelope (Section 4.3.1)",
        "side_force_surface_stall": "side-force-surface stall, eq. (3.22)",
    }
    for name, covers in structural.items():
        need(name, covers)
    hm = {m["signal"] for m in cfg.monitors if m.get("min") is not None and m.get("max") is not None}
    for ch in servo.HYDRAULIC_CHANNELS:
        if f"servo.{ch}.hinge_moment" not in hm:
            out.append(
                Finding(
                    "safety coverage",
                    FAIL,
                    f"no min/max monitor on servo.{ch}.hinge_moment (relief-valve failure, Table 4.1 design moment)",
                    f"add `- signal: servo.{ch}.hinge_moment` with min and max to monitors in {f}",
                )
            )
    for prefix in ("cmd", "tifs", "air", "err", "servo"):
        if prefix not in cfg.inputs:
            out.append(
                Finding(
                    "safety coverage",
                    FAIL,
                    f"no data-age limit on the input {prefix}",
                    f"add inputs.{prefix}.stale_after_frames to {f}",
                )
            )
    rig_nodes = [n.name for n in desc.nodes if n.name != "safety_trip"]
    unsupervised = [n for n in rig_nodes if n not in cfg.required_nodes]
    for n in unsupervised:
        # the pilot source feeds no input of the safety trip: its loss shows as the feel system's (pilot forces)
        status = WARN if n == "pilot_source" and "feel_system" in cfg.required_nodes else FAIL
        out.append(
            Finding(
                "safety coverage",
                status,
                f"node {n} is not in required_nodes: its loss trips only through the data it starves",
                f"add {n} to required_nodes in {f} (and a topic of it to the safety trip's inputs)",
            )
        )
    if not any(x.failed for x in out):
        out.append(
            _ok(
                "safety coverage",
                f"{len(signals.SERVO_CHANNELS)} servo channels, {len(structural)} structural and envelope limits, "
                f"{len(cfg.inputs)} input ages, {len(cfg.required_nodes)} supervised nodes",
            )
        )
    return out


def static_checks(
    desc: Any, scenario: Any, extra: Mapping[str, Mapping[str, Any]] | None = None, clock: str | None = None
) -> list[Finding]:
    """The checks that need no running graph (``tifs rig`` runs them before it starts anything)."""
    try:
        params = node_parameters(desc, extra)
    except ConfigError as exc:
        return [Finding("config", FAIL, str(exc), f"correct {exc.file}")]
    common = {"clock_mode": clock or desc.clock, "scenario": scenario.name, "frame_rate": float(scenario.frame_rate)}
    for n in params:
        params[n] = {**common, **params[n]}
    out = check_configs(params, scenario)
    out += check_parameters(desc, params, where=f"{desc.parameters_file.name}, {desc.file} and --param")
    out += check_safety_coverage(str(params.get("safety_trip", {}).get("safety_config", "safety.yaml")), desc)
    return out


# ----------------------------------------------------------------------------------------------------------
# Graph checks
# ----------------------------------------------------------------------------------------------------------
def check_active(client: Any, names: Iterable[str]) -> list[Finding]:
    """Every node answers its lifecycle get_state with ``active`` (a node not in the ROS graph is not asked)."""
    names = list(names)
    out = []
    present = set(client.node_names())
    for name in names:
        state = client.get_state(name, 2.0) if name in present else None
        if state != "active":
            out.append(
                Finding(
                    "nodes active",
                    FAIL,
                    f"{name} is {state or 'not answering its lifecycle services'}",
                    f"start it (`tifs rig` does) and activate it: `ros2 lifecycle set /{name} activate`"
                    if state
                    else f"start {name}: `ros2 run tifs_vss {name}` (see logs/{name}.log)",
                )
            )
    if not out:
        out.append(_ok("nodes active", f"{len(names)} nodes active"))
    return out


def _qos_text(q: Any) -> str:
    from rclpy.qos import DurabilityPolicy, ReliabilityPolicy

    rel = {ReliabilityPolicy.RELIABLE: "reliable", ReliabilityPolicy.BEST_EFFORT: "best_effort"}.get(
        q.reliability, str(q.reliability)
    )
    dur = {DurabilityPolicy.VOLATILE: "volatile", DurabilityPolicy.TRANSIENT_LOCAL: "transient_local"}.get(
        q.durability, str(q.durability)
    )
    return f"{rel}/{dur}"


def check_links(
    client: Any,
    panel: pp.PatchPanel | None = None,
    names: Iterable[str] | None = None,
    aliases: Mapping[str, str] | None = None,
) -> list[Finding]:
    """QoS compatibility, type hashes and publishers of every patch-panel topic.

    ``names``: the nodes of the graph (the publishers check is made for topics whose source is one of them);
    ``aliases``: patch-panel source -> the node that stands in for it (``--servos zenoh``: the servo bridge
    publishes the servo emulator's topics)."""
    from ..nodes.framework import qos_profile

    panel = panel or pp.default()
    nodes = set(names or ())
    aliases = dict(aliases or {})
    node = client.node
    out: list[Finding] = []
    links = 0
    for prefix, t in panel.topics.items():
        if t.source == "patch":
            continue
        pubs = node.get_publishers_info_by_topic(t.topic)
        subs = node.get_subscriptions_info_by_topic(t.topic)
        out += _type_findings(t, pubs, subs)
        source = aliases.get(t.source, t.source)
        if nodes and source in nodes:
            out += _publisher_findings(t, pubs, source)
        qos, n = _qos_findings(prefix, t, pubs, subs, qos_profile(t.qos, panel))
        out += qos
        links += n
    if not any(f.status != PASS for f in out if f.check in ("QoS",)):
        out.append(_ok("QoS", f"{links} publisher-subscription links compatible"))
    if not any(f.check == "type hashes" for f in out):
        out.append(_ok("type hashes", "every endpoint's RIHS01 type hash matches this install"))
    if nodes and not any(f.check == "publishers" for f in out):
        out.append(_ok("publishers", "every topic published by its source node only"))
    return out


def _type_findings(t: pp.Topic, pubs: list[Any], subs: list[Any]) -> list[Finding]:
    """Every endpoint of topic ``t`` has the patch panel's type, with this install's RIHS01 type hash."""
    out = []
    expected_hash = type_hash(f"tifs_msgs/msg/{t.type}")
    for e in [*pubs, *subs]:
        got = str(e.topic_type_hash)
        role = "publisher" if e in pubs else "subscription"
        if e.topic_type != f"tifs_msgs/msg/{t.type}":
            out.append(
                Finding(
                    "type hashes",
                    FAIL,
                    f"{t.topic}: {role} {e.node_name} uses {e.topic_type}, the patch panel says {t.type}",
                    f"fix {e.node_name}'s type or remapping of {t.topic}",
                )
            )
        elif expected_hash and got != expected_hash:
            out.append(
                Finding(
                    "type hashes",
                    FAIL,
                    f"{t.topic}: {role} {e.node_name} has {t.type} {got[:18]}..., this install {expected_hash[:18]}...",
                    f"rebuild tifs_msgs on that host from the same .msg files (`colcon build --packages-select "
                    f"tifs_msgs`), then restart {e.node_name}",
                )
            )
    return out


def _publisher_findings(t: pp.Topic, pubs: list[Any], source: str) -> list[Finding]:
    """Topic ``t`` has ``source`` (its patch-panel source, or the node standing in for it) as only publisher."""
    sources = sorted({e.node_name for e in pubs})
    if sources == [source]:
        return []
    return [
        Finding(
            "publishers",
            FAIL,
            f"{t.topic}: publishers {sources or 'none'}, expected only {source}",
            "stop the extra publisher (a second graph on this ROS_DOMAIN_ID, a replay, a stray tool)"
            if len(sources) > 1 or (sources and source not in sources)
            else f"activate {source}",
        )
    ]


def _qos_findings(prefix: str, t: pp.Topic, pubs: list[Any], subs: list[Any], want: Any) -> tuple[list[Finding], int]:
    """Each publisher of topic ``t`` offers the patch panel's profile ``want``, and each publisher-subscription
    pair is compatible (``rclpy.qos.qos_check_compatible``); also returns the number of pairs checked."""
    from rclpy.qos import QoSCompatibility, qos_check_compatible

    out = []
    links = 0
    profile = f"the patch panel's {t.qos} profile"
    for p in pubs:
        pub_ok = (p.qos_profile.reliability, p.qos_profile.durability) == (want.reliability, want.durability)
        if not pub_ok:
            out.append(
                Finding(
                    "QoS",
                    FAIL,
                    f"{t.topic}: {p.node_name} offers {_qos_text(p.qos_profile)}, {profile} is {_qos_text(want)}",
                    f"publish {t.topic} with tifs_vss.nodes.framework.topic_qos({prefix!r})",
                )
            )
        for s in subs:
            links += 1
            compat, reason = qos_check_compatible(p.qos_profile, s.qos_profile)
            if compat == QoSCompatibility.ERROR:
                # the end that departs from the patch panel's profile is the one to fix
                fix = (
                    f"subscribe {s.node_name} with {profile} ({_qos_text(want)})"
                    if pub_ok
                    else f"publish from {p.node_name} with {profile} ({_qos_text(want)})"
                )
                out.append(
                    Finding(
                        "QoS", FAIL, f"{t.topic}: {p.node_name} -> {s.node_name} incompatible: {reason.strip()}", fix
                    )
                )
            elif compat == QoSCompatibility.WARNING:
                out.append(
                    Finding(
                        "QoS",
                        WARN,
                        f"{t.topic}: {p.node_name} -> {s.node_name}: {reason.strip()}",
                        f"use {profile} on both ends",
                    )
                )
    return out, links


def _get_parameters(client: Any, node: str, names: list[str]) -> dict[str, Any] | None:
    from rcl_interfaces.srv import GetParameters
    from rclpy.parameter import parameter_value_to_python

    resp = client.call(GetParameters, f"/{node}/get_parameters", GetParameters.Request(names=names), 5.0)
    if resp is None:
        return None
    return {n: parameter_value_to_python(v) for n, v in zip(names, resp.values, strict=False)}


def check_running_parameters(client: Any, nodes: Iterable[Any]) -> list[Finding]:
    """Parameters of the running nodes (``nodes``: their NodeSpecs): range, one frame rate, scenario and clock."""
    from ..nodes.container import node_class

    out: list[Finding] = []
    seen: dict[str, dict[str, Any]] = {}
    for n in nodes:
        cls = node_class(n.executable)
        specs = {s.name: s for s in cls.all_parameters()} if cls else {}
        values = _get_parameters(client, n.name, [*specs, "use_sim_time"])
        if values is None:
            out.append(Finding("parameters", FAIL, f"{n.name}: no answer from get_parameters", f"is {n.name} running?"))
            continue
        seen[n.name] = values
        for name, spec in specs.items():
            reason = spec.check(values.get(name))
            if reason:
                out.append(
                    Finding(
                        "parameters",
                        FAIL,
                        f"{n.name}: {name} = {values.get(name)!r}, expected {reason}",
                        f"restart {n.name} with {name} set to {reason}",
                    )
                )
    for key, check in (("frame_rate", "parameters"), ("scenario", "parameters"), ("clock_mode", "clock")):
        vals = {n: v.get(key) for n, v in seen.items()}
        if len(set(map(str, vals.values()))) > 1:
            out.append(
                Finding(check, FAIL, f"{key} differs across nodes: {vals}", f"start every node with the same {key}")
            )
    sim = {n: bool(v.get("use_sim_time")) for n, v in seen.items()}
    if len(set(sim.values())) > 1:
        out.append(
            Finding(
                "clock",
                FAIL,
                f"use_sim_time differs across nodes: {sim}",
                "set use_sim_time alike on every node (the VSS nodes keep time by frame counter: false)",
            )
        )
    elif any(sim.values()) and client.count_publishers("/clock") < 1:
        out.append(
            Finding(
                "clock",
                FAIL,
                "use_sim_time is true but /clock has no publisher",
                "run the airframe in lockstep (it publishes /clock) or set use_sim_time false",
            )
        )
    if not any(f.failed for f in out if f.check == "parameters"):
        out.append(_ok("parameters", f"{len(seen)} nodes: every parameter in range, one frame rate and scenario"))
    if not any(f.failed for f in out if f.check == "clock"):
        modes = {str(v.get("clock_mode")) for v in seen.values()}
        out.append(
            _ok("clock", f"clock_mode {'/'.join(sorted(modes))} and use_sim_time {any(sim.values())} everywhere")
        )
    return out


def graph_checks(client: Any, desc: Any, nodes: Iterable[Any] | None = None) -> list[Finding]:
    """The checks of a running graph (``tifs rig`` runs them after bring-up, before it engages).

    ``nodes``: the NodeSpecs of the graph as started (``Rig.nodes()``; default the description's)."""
    specs = list(nodes) if nodes is not None else list(desc.nodes)
    names = [n.name for n in specs]
    aliases = {d.name: n.name for d in desc.nodes for n in specs if d.role and n.role == d.role and d.name != n.name}
    out = check_active(client, names)
    down = {f.detail.split()[0] for f in out if f.failed}
    out += check_links(client, names=names, aliases=aliases)
    out += check_running_parameters(client, [n for n in specs if n.name not in down])  # the rest were named above
    return out


# ----------------------------------------------------------------------------------------------------------
# Report and the subcommand
# ----------------------------------------------------------------------------------------------------------
def report(findings: list[Finding], stream: Any = None, summary: bool = True) -> str:
    """The findings as text: one line each, a fix under each warning or failure, then (``summary``) the count."""
    lines = []
    for f in findings:
        mark = {PASS: "ok  ", WARN: "WARN", FAIL: "FAIL"}[f.status]
        lines.append(f"[{mark}] {f.check}: {f.detail}")
        if f.fix and f.status != PASS:
            lines.append(f"        fix: {f.fix}")
    n_fail = sum(f.failed for f in findings)
    n_warn = sum(f.status == WARN for f in findings)
    if summary:
        lines.append(f"doctor: {n_fail} failed, {n_warn} warnings, {len(findings) - n_fail - n_warn} passed")
    text = "\n".join(lines)
    if stream is not None:
        print(text, file=stream, flush=True)
    return text


__all__ = [
    "Finding",
    "check_active",
    "check_configs",
    "check_links",
    "check_parameters",
    "check_running_parameters",
    "check_safety_coverage",
    "graph_checks",
    "node_parameters",
    "report",
    "static_checks",
]
