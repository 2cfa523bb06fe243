"""Run one VSS node as its own process (its ros2-run executable) and drive it frame by frame over DDS.

The per-node tests (test_node_<name>.py) feed a node the same input records they feed its core block in
this process, and check that the node's outputs equal the block's, frame for frame: the node adds transport,
lifecycle and synchronization, never numbers.
"""

from __future__ import annotations

import math
import signal
import subprocess
from typing import Any

from tifs_vss.core.contract import patch_panel, signals
from tifs_vss.io import convert
from tifs_vss.nodes.framework import message_type, topic_qos
from tifs_vss.rig.graph_client import GraphClient, wait_for


def ros2_run(executable: str) -> str:
    from ament_index_python.packages import get_package_prefix

    return f"{get_package_prefix('tifs_vss')}/lib/tifs_vss/{executable}"


def same(a: Any, b: Any) -> list[str]:
    """Fields where two records differ (NaN equals NaN): empty when they are the same.

    Stamps travel in a std_msgs/Header, whole nanoseconds, so they agree to 1 ns; a stamp of exactly 0.0
    (frame 0 in lockstep) comes back as NaN, because tifs_vss.io.convert reads a zero header stamp as "unknown".
    Both are the message's doing, not the node's; every other field must be bit-identical.
    """
    da, db = signals.to_dict(a), signals.to_dict(b)
    out = []
    for key in [k for k in da if k.endswith("stamp")]:
        sa, sb = da.pop(key), db.pop(key, math.nan)
        if sa != 0.0 and sb != 0.0 and not (math.isnan(sa) and math.isnan(sb)) and not abs(sa - sb) <= 1e-9:
            out.append(f"{key}: {sa!r} != {sb!r}")
    for k in da:
        x, y = da[k], db.get(k)
        if isinstance(x, float) and isinstance(y, float) and math.isnan(x) and math.isnan(y):
            continue
        if x != y:
            out.append(f"{k}: {x!r} != {y!r}")
    return out


def wait_matched(pubs: dict, subs: dict, timeout: float = 30.0, what: str = "the node") -> None:
    """Until every publisher of ours has matched a subscription and every subscription of ours a publisher (DDS
    matching, both ends seen from here; the node's own publishers are created at activation, when its
    participant already knows our subscriptions, so they match at once), or fail saying which did not."""

    def unmatched() -> list[str]:
        out = [f"our {p} publisher" for p, pub in pubs.items() if pub.get_subscription_count() < 1]
        return out + [f"our {p} subscription" for p, sub in subs.items() if sub.get_publisher_count() < 1]

    wait_for(lambda: not unmatched(), timeout)
    assert not unmatched(), f"{what}: not matched after {timeout:g} s: {', '.join(unmatched())}"


class NodeUnderTest:
    """One node process, this process publishing its inputs and collecting its outputs."""

    def __init__(self, executable: str, inputs: list[str], outputs: list[str], env: dict, params: dict | None = None):
        self.name = executable
        panel = patch_panel.default()
        self.client = GraphClient(f"test_{executable}")
        self.pubs = {p: self.client.publisher(panel.topics[p].topic, message_type(p), topic_qos(p)) for p in inputs}
        self.received: dict[str, list] = {p: [] for p in outputs}
        self.subs = {
            p: self.client.subscribe(
                panel.topics[p].topic,
                message_type(p),
                lambda m, p=p: self.received[p].append(convert.from_msg(m)),
                topic_qos(p),
            )
            for p in outputs
        }
        args = [ros2_run(executable), "--ros-args", "-p", "diagnostics_period:=0.2"]
        for k, v in (params or {}).items():
            args += ["-p", f"{k}:={v}"]
        self.proc = subprocess.Popen(args, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)

    def bring_up(self, timeout: float = 30.0) -> None:
        c = self.client
        assert wait_for(lambda: self.proc.poll() is not None or c.get_state(self.name, 0.5) == "unconfigured", timeout)
        assert self.proc.poll() is None, self.proc.stdout.read()
        assert c.change_state(self.name, "configure"), (c.diagnostic(self.name) or {}).get("message")
        assert c.change_state(self.name, "activate")
        wait_matched(self.pubs, self.subs, timeout, self.name)

    def send(self, prefix: str, record: Any) -> None:
        self.pubs[prefix].publish(convert.to_msg(record))

    def wait(self, prefix: str, n: int, timeout: float = 10.0) -> list:
        assert wait_for(lambda: len(self.received[prefix]) >= n, timeout), (
            f"{self.name}: {len(self.received[prefix])} of {n} {prefix} messages; "
            f"diagnostics {self.client.diagnostic(self.name)}"
        )
        return self.received[prefix]

    def wait_frame(self, prefix: str, k: int, timeout: float = 10.0) -> Any:
        """The first record of frame k on an output (re-sent frames arrive more than once)."""
        assert wait_for(lambda: any(r.frame == k for r in self.received[prefix]), timeout), (
            f"{self.name}: no {prefix} frame {k}; diagnostics {self.client.diagnostic(self.name)}"
        )
        return next(r for r in self.received[prefix] if r.frame == k)

    def diagnostic(self, **expect: str) -> dict | None:
        """The node's latest /diagnostics values, waiting (up to 5 s) until they show ``expect``."""

        def current():
            d = self.client.diagnostic(self.name)
            return d if d and all(str(d.get(k)) == str(v) for k, v in expect.items()) else None

        return wait_for(current, 5.0) or self.client.diagnostic(self.name)

    def stop(self) -> tuple[int, str]:
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
        try:
            rc = self.proc.wait(timeout=15)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            rc = self.proc.wait()
        out = self.proc.stdout.read()
        self.client.close()
        return rc, out


def trimmed_frame(k: int, servos_engaged: bool = False) -> dict[str, Any]:
    """Consistent records of one frame with the TIFS trimmed at the Section 5.3 condition (tifs_vss.core.physics.trim):
    state and air data at the trim, surfaces and commands at the trim controls, zero errors and gusts."""
    from tifs_vss.core.physics import aircraft, trim

    global _TRIM
    if "_TRIM" not in globals():
        tifs_model = aircraft.load_aircraft("tifs.yaml")
        _TRIM = trim.require_converged(trim.trim(tifs_model, trim.load_condition("conditions/section_5_3.yaml")))
    r = _TRIM
    t = k * 0.01
    state = signals.AircraftState(frame=k, stamp=t, reference=2, **{n: float(v) for n, v in r.outputs.items()})
    air = signals.AirData(
        frame=k,
        stamp=t,
        alpha_vane=state.alpha,
        beta_vane=state.beta,
        true_airspeed=state.airspeed,
        equivalent_airspeed=state.equivalent_airspeed,
        calibrated_airspeed=state.equivalent_airspeed,
        indicated_airspeed=state.equivalent_airspeed,
        pressure_altitude=state.altitude,
        mach=state.mach,
    )
    cmd = signals.SurfaceCommands(frame=k, stamp=t, source="model_following", **r.controls)
    servo = signals.ServoStates(frame=k, stamp=t, heartbeat_fresh=True, vss_engaged=servos_engaged, thrust=r.thrust)
    for c, v in r.controls.items():
        setattr(servo, c, signals.ServoState(command=v, position=v, rate=0.0, hinge_moment=0.0))
    zero_err = {f: 0.0 for f in signals.to_dict(signals.FollowingErrors()) if f.startswith(("e_", "int_"))}
    err = signals.FollowingErrors(frame=k, stamp=t, **zero_err)
    gust = signals.GustEstimate(
        frame=k,
        stamp=t,
        source=1,
        **dict.fromkeys(("alpha_g", "beta_g", "airspeed_g", "p_g", "q_g", "r_g", "u_g", "v_g", "w_g"), 0.0),
    )
    model_ctl = signals.ModelControls(frame=k, stamp=t, elevator=0.0, aileron=0.0, rudder=0.0, throttle=0.0)
    model_tcg = signals.AircraftState(**{**signals.to_dict(state), "reference": 1})
    return {
        "tifs": state,
        "air": air,
        "cmd": cmd,
        "servo": servo,
        "err": err,
        "gust": gust,
        "model_ctl": model_ctl,
        "model_tcg": model_tcg,
    }
