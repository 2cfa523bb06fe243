"""The safety trip of AFFDL-TR-72-39 Sections IV.3.1, VIII and IX as a state machine, tested transition by
transition with a clock passed in, closed with the real servo emulator (docs/architecture.md steps 6 and 7)."""

import copy
import dataclasses
import functools
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from tifs_vss.core.blocks import safety, safety_checks, safety_config, servo
from tifs_vss.core.blocks.safety import State
from tifs_vss.core.contract import signals
from tifs_vss.core.contract.config import ConfigError
from tifs_vss.core.contract.units import DEG, KT
from tifs_vss.core.physics import atmosphere

DT = 0.01
Q = float(atmosphere.dynamic_pressure(190.0 * KT, 0.0))  # Section 3.3 example: 190 kt at sea level
ALPHA = 0.68 * DEG
CFG = safety_config.load_config()
SERVO_CFG = servo.load_config()


@functools.cache
def _aircraft():
    """The TIFS weight and wing area (config/tifs.yaml, Table 3.2) for the C_L of (3.17)."""
    from tifs_vss.core.physics.aircraft import load_aircraft

    return load_aircraft("tifs.yaml")


SAFETY_PILOT = dict(
    elevator=0.0,
    aileron=0.0,
    rudder=0.0,
    throttle=66.3 * DEG,
    side_force_surface=0.0,
    direct_lift_flap=9.0 * DEG,
    fowler_flap=0.0,
    gear=0.0,
)


class Rig:
    """The safety trip and the servos in the frame order of docs/architecture.md, at the 190-kt trim."""

    def __init__(self, config=None, batch_shape=()):
        self.trip = safety.SafetyTrip(
            config or CFG, servo_config=SERVO_CFG, aircraft=_aircraft(), batch_shape=batch_shape
        )
        self.servos = servo.ServoEmulator(
            SERVO_CFG, thrust=lambda d, v, h: 0.0 * np.asarray(d), batch_shape=batch_shape
        )
        self.servos.reset(SAFETY_PILOT)
        self.k = 0
        self.servo_prev = None
        self.history = []

    def records(self, k, **over):
        t = k * DT
        rec = {
            "cmd": signals.SurfaceCommands(frame=k, stamp=t, source="model_following", **SAFETY_PILOT),
            "tifs": signals.AircraftState(
                frame=k,
                stamp=t,
                alpha=ALPHA,
                beta=0.0,
                p=0.0,
                q=0.0,
                r=0.0,
                n_x=0.02,
                n_y=0.0,
                n_z=-1.0,
                dynamic_pressure=Q,
                airspeed=190.0 * KT,
                equivalent_airspeed=190.0 * KT,
            ),
            "air": signals.AirData(frame=k, stamp=t, equivalent_airspeed=190.0 * KT),
            "err": signals.FollowingErrors(frame=k, stamp=t, **dict.fromkeys(CFG.following_error["limits"], 0.0)),
        }
        for key, value in over.items():
            prefix, _, field = key.partition("__")
            if field:
                setattr(rec[prefix], field, value)
            else:
                rec[prefix] = value
        return rec

    def frame(self, servo_record="live", input_ages=None, nodes_active=None, **over):
        k = self.k
        r = self.records(k, **over)
        sv = self.servo_prev if servo_record == "live" else servo_record
        status, enable = self.trip.step(
            k,
            k * DT,
            cmd=r["cmd"],
            tifs=r["tifs"],
            air=r["air"],
            err=r["err"],
            servo=sv,
            input_ages=input_ages,
            nodes_active=nodes_active,
        )
        sp = signals.SurfaceCommands(frame=k, stamp=k * DT, **SAFETY_PILOT)
        self.servo_prev = self.servos.step(DT, r["cmd"], enable, sp, Q, ALPHA)
        self.history.append((status, enable, self.servo_prev))
        self.k += 1
        return status, enable, self.servo_prev

    def run(self, n, **kw):
        return [self.frame(**kw) for _ in range(n)][-1]

    def engage(self):
        self.run(3)
        ok, why = self.trip.request_engage(self.k, "test_engineer")
        assert ok, why
        status, enable, sv = self.frame()
        assert status.state == State.ENGAGED and enable.engage and sv.vss_engaged, status.message
        return self


def _config_file(tmp_path: Path, edit) -> Path:
    data = yaml.safe_load((Path(safety.__file__).parents[3] / "config" / "safety.yaml").read_text())
    edit(data)
    p = tmp_path / "safety.yaml"
    p.write_text(yaml.safe_dump(data))
    return p


# --- power-up and engagement ----------------------------------------------------------------------------
def test_power_up_is_disengaged_with_a_heartbeat_every_frame():
    rig = Rig()
    s0, e0, _ = rig.frame()
    assert s0.state == State.DISENGAGED and not e0.engage and not s0.ready_to_engage
    assert "servo stale" in s0.message  # no servo states yet: frame 0 has no servo[k-1]
    s1, e1, _ = rig.frame()
    assert s1.ready_to_engage and s1.message == "disengaged, ready to engage"
    assert (e0.sequence, e1.sequence) == (1, 2) and e1.frame == 1 and e1.stamp == pytest.approx(DT)
    assert not s1.engage_light and not s1.trip_latched and s1.cause == safety_checks.CAUSE_NONE


def test_engage_at_the_requested_frame_and_not_before():
    """Engage.srv at_frame: engaged at the first frame >= at_frame where the conditions hold."""
    rig = Rig()
    rig.run(3)
    ok, reason = rig.trip.request_engage(10, "evaluation_pilot")
    assert ok and reason == "engage pending at frame 10"
    for k in range(3, 10):
        s, e, sv = rig.frame()
        assert s.state == State.DISENGAGED and "engage pending" in s.message and not e.engage, k
    s, e, sv = rig.frame()
    assert rig.k - 1 == 10 and s.state == State.ENGAGED and s.engage_light and e.engage and sv.vss_engaged


def test_engage_waits_for_the_conditions_then_engages():
    """Section VIII: engage when hinge moments are low; a pending request engages when they become so."""
    rig = Rig()
    rig.run(3)
    hot = copy.deepcopy(rig.servos.hydraulic.trim_reference)
    rig.servos.retrim("elevator", 4.0 * DEG)  # mistrimmed: elevator hinge moment near its limit
    rig.frame()
    rig.trip.request_engage(0, "rig")
    s, e, _ = rig.frame()
    assert s.state == State.DISENGAGED and "elevator hinge moment" in s.message and not e.engage
    rig.servos.hydraulic.trim_reference[...] = hot  # the safety pilot retrims
    rig.frame()  # servo[k-1] still shows the old moment
    s, e, _ = rig.frame()
    assert s.state == State.ENGAGED and e.engage


def test_engage_request_times_out():
    rig = Rig()
    rig.run(3)
    rig.trip.request_engage(5, "rig")
    n = CFG.engage_timeout_frames
    s = rig.run(5 + n - 3 + 1, cmd__elevator=5.0 * DEG)[0]  # command far from the surface: never ready
    assert s.state == State.DISENGAGED and "pending" in s.message
    s = rig.frame(cmd__elevator=5.0 * DEG)[0]
    assert s.state == State.DISENGAGED and s.message.startswith("engage request timed out: elevator command")
    assert rig.trip.state == State.DISENGAGED


def test_engage_refused_from_an_unauthorized_station_and_when_engaged():
    rig = Rig().engage()
    assert rig.trip.request_engage(0, "rig") == (False, "already engaged")
    rig2 = Rig()
    ok, why = rig2.trip.request_engage(0, "safety_pilot")
    assert not ok and "may not engage" in why


# --- trips ----------------------------------------------------------------------------------------------
def test_injected_limit_exceedance_trips_within_the_frame_and_the_heartbeat_drops():
    """The trip acts before the servos (step 6 before 7): the exceeding command never reaches a surface."""
    rig = Rig().engage()
    rig.run(5)
    k = rig.k
    s, e, sv = rig.frame(cmd__elevator=14.0 * DEG)
    assert s.state == State.TRIPPED and s.trip_latched and s.disengage_warning and not s.engage_light
    assert not e.engage and not sv.vss_engaged and sv.elevator.command == 0.0
    assert s.cause == safety_checks.CAUSE_LIMIT and s.signal == "cmd.elevator"
    assert s.value == pytest.approx(14.0 * DEG) and s.limit == pytest.approx(12.0 * DEG)
    assert s.trip_frame == k and s.trip_stamp == pytest.approx(k * DT)
    assert s.message.startswith(f"TRIP frame {k}: cmd.elevator = 0.2443 rad (14 deg) beyond 0.2094 rad (12 deg)")
    rec = rig.trip.trip_log[-1]
    assert (rec.cause, rec.signal, rec.frame, rec.stamp) == (safety_checks.CAUSE_LIMIT, "cmd.elevator", k, k * DT)


def test_dump_from_any_station_trips_the_next_frame_and_latches():
    """Section VIII: 'any of the four pilots or the test engineers pushing the dump button'."""
    for station in ("evaluation_pilot", "safety_pilot", "test_engineer", "ground_station"):
        rig = Rig().engage()
        ok, _ = rig.trip.dump(station)
        assert ok and rig.trip.state == State.TRIPPED
        k = rig.k
        s, e, sv = rig.frame()
        assert s.state == State.TRIPPED and s.cause == safety_checks.CAUSE_DUMP and s.trip_frame == k
        assert not e.engage and not sv.vss_engaged and station in s.message
    rig = Rig()
    rig.run(2)
    rig.trip.dump("rig")
    assert rig.frame()[0].state == State.TRIPPED  # a dump latches even when disengaged
    rig = Rig().engage()
    rig.frame(cmd__elevator=14.0 * DEG)
    assert rig.trip.dump("safety_pilot") == (True, "dump from safety_pilot: already disengaged by a latched trip")
    assert rig.frame()[0].signal == "cmd.elevator"  # the first cause stays on record


def test_reset_rules_and_no_automatic_reengagement():
    rig = Rig().engage()
    rig.frame(cmd__aileron=30.0 * DEG)  # beyond the 17.4 deg hinge-moment limit at 190 kt
    assert rig.trip.request_engage(0, "rig") == (False, "trip latched: reset it first")
    ok, why = rig.trip.reset("evaluation_pilot")
    assert not ok and "may not reset" in why
    rig.frame(cmd__aileron=30.0 * DEG)  # the cause is still there
    ok, why = rig.trip.reset("test_engineer")
    assert not ok and why.startswith("cause still present: cmd.aileron")
    rig.frame()
    ok, why = rig.trip.reset("test_engineer")
    assert ok and "new engage request" in why
    assert rig.trip.reset("test_engineer") == (False, "no trip latched")
    for _ in range(50):
        s, e, sv = rig.frame()
        assert s.state == State.DISENGAGED and s.ready_to_engage and not e.engage and not sv.vss_engaged
    rig.trip.request_engage(0, "rig")
    assert rig.frame()[0].state == State.ENGAGED


@pytest.mark.parametrize("prefix", ["cmd", "tifs", "air", "err", "servo"])
@pytest.mark.parametrize("mode", ["missing", "frozen"])
def test_stale_input_trips_after_exactly_the_configured_frames(prefix, mode):
    """docs/architecture.md: data age, not DDS liveliness. The input stops after frame k0; the trip comes at
    k0 + stale_after_frames (+ the servo's nominal one-frame lag), not a frame earlier or later."""
    rig = Rig().engage()
    rig.run(3)
    n, lag = CFG.inputs[prefix].stale_after_frames, CFG.inputs[prefix].lag_frames
    last = rig.history[-1][2] if prefix == "servo" else rig.records(rig.k - 1)[prefix]
    k0 = last.frame - (1 if prefix == "servo" and mode == "missing" else 0)  # servo[k0] arrives at k0 + 1
    for k in range(rig.k, k0 + n + lag + 2):
        kw = {}
        value = None if mode == "missing" else last
        if prefix == "servo":
            kw["servo_record"] = value
        else:
            kw[prefix] = value
        s, e, _ = rig.frame(**kw)
        if k < k0 + n + lag:
            assert s.state == State.ENGAGED, (k, s.message)
        else:
            assert s.state == State.TRIPPED and s.cause == safety_checks.CAUSE_STALE and s.signal == prefix, k
            assert s.trip_frame == k0 + n + lag and not e.engage
            break


def test_stale_input_from_node_ages():
    """In the graph the node passes the ages it measured; they take precedence over the frame counters."""
    rig = Rig().engage()
    n = CFG.inputs["air"].stale_after_frames
    ages = {p: 0 for p in CFG.inputs}
    assert rig.frame(input_ages={**ages, "air": n - 1})[0].state == State.ENGAGED
    s = rig.frame(input_ages={**ages, "air": n})[0]
    assert s.state == State.TRIPPED and s.cause == safety_checks.CAUSE_STALE and s.signal == "air"


@pytest.mark.parametrize(
    "key, value",
    [
        ("tifs__alpha", math.nan),
        ("cmd__rudder", math.inf),
        ("air__equivalent_airspeed", -math.inf),
        ("tifs__n_z", math.nan),
    ],
)
def test_nan_or_inf_trips(key, value):
    rig = Rig().engage()
    s = rig.frame(**{key: value})[0]
    assert s.state == State.TRIPPED and s.cause == safety_checks.CAUSE_NON_FINITE
    assert s.signal == key.replace("__", ".")


def test_nan_command_on_a_channel_without_vss_command_is_allowed():
    rig = Rig().engage()
    assert rig.run(5, cmd__gear=math.nan, cmd__fowler_flap=math.nan)[0].state == State.ENGAGED


def test_nan_while_disengaged_blocks_engagement_without_latching():
    rig = Rig()
    rig.run(2)
    s = rig.frame(tifs__beta=math.nan)[0]
    assert s.state == State.DISENGAGED and not s.trip_latched and not s.ready_to_engage
    assert "tifs.beta is not finite" in s.message


BUILTIN_CASES = [
    ("cmd__aileron", 20.0 * DEG, safety_checks.CAUSE_LIMIT, "cmd.aileron"),  # hinge moment: 17.4 deg at 190 kt
    ("cmd__direct_lift_flap", 37.0 * DEG, safety_checks.CAUSE_LIMIT, "cmd.direct_lift_flap"),  # (3.14)
    ("tifs__alpha", 10.0 * DEG, safety_checks.CAUSE_COMBINATION, "limits.stall"),  # (3.15): 9.35 deg at 9 deg DLF
    ("tifs__alpha", -7.5 * DEG, safety_checks.CAUSE_COMBINATION, "limits.buffet"),  # (3.16): -6.85 deg
    ("tifs__n_z", -0.45, safety_checks.CAUSE_COMBINATION, "limits.aft_fuselage"),  # (3.17): C_L .21 < .261
    ("air__equivalent_airspeed", 296.0 * KT, safety_checks.CAUSE_LIMIT, "air.equivalent_airspeed"),  # (3.18)
    ("tifs__beta", 9.0 * DEG, safety_checks.CAUSE_COMBINATION, "limits.vertical_tail"),  # (4.20): 1010/122.2 = 8.3 deg
    ("tifs__n_z", -2.2, safety_checks.CAUSE_COMBINATION, "limits.load_factor"),  # 2.125 g at 75 %
    ("cmd__side_force_surface", 22.0 * DEG, safety_checks.CAUSE_COMBINATION, "limits.side_force_surface_stall"),
]


@pytest.mark.parametrize("key, value, cause, signal", BUILTIN_CASES)
def test_builtin_limits_trip(key, value, cause, signal):
    rig = Rig().engage()
    s = rig.frame(**{key: value})[0]
    assert s.state == State.TRIPPED and s.cause == cause and s.signal == signal, s.message


def test_builtin_limits_do_not_trip_inside():
    rig = Rig().engage()
    for key, value in [
        ("cmd__aileron", 15.0 * DEG),
        ("tifs__alpha", 9.0 * DEG),
        ("tifs__beta", 7.5 * DEG),
        ("tifs__n_z", -2.05),
        ("air__equivalent_airspeed", 294.0 * KT),
    ]:
        s = rig.frame(**{key: value})[0]
        assert s.state == State.ENGAGED, (key, s.message)


def test_fowler_flap_against_equivalent_airspeed():
    """(3.19): delta_F <= (40/66)(206 - V_e) = 9.7 deg at 190 KEAS."""
    rig = Rig().engage()
    sv = copy.deepcopy(rig.servo_prev)
    sv.fowler_flap.position = 12.0 * DEG
    s = rig.frame(servo_record=sv)[0]
    assert s.state == State.TRIPPED and s.signal == "servo.fowler_flap.position"
    assert s.limit == pytest.approx(40.0 / 66.0 * 16.0 * DEG)


def test_servo_failure_and_servo_link_trip():
    rig = Rig().engage()
    rig.servos.set_failure("rudder", servo.FAILURE_HARDOVER)
    rig.frame()
    s = rig.frame()[0]
    assert s.state == State.TRIPPED and s.signal == "servo.rudder.failure" and s.value == servo.FAILURE_HARDOVER
    rig = Rig().engage()
    sv = copy.deepcopy(rig.servo_prev)
    sv.vss_engaged = False
    s = rig.frame(servo_record=sv)[0]
    assert s.state == State.TRIPPED and s.cause == safety_checks.CAUSE_LINK_LOST


def test_node_supervision():
    nodes = dict.fromkeys(CFG.required_nodes, True)
    rig = Rig()
    rig.run(2, nodes_active=nodes)
    s = rig.frame(nodes_active={**nodes, "airframe": False})[0]
    assert not s.ready_to_engage and "node not active: airframe" in s.message
    rig = Rig().engage()
    s = rig.frame(nodes_active={**nodes, "model_following": False})[0]
    assert s.state == State.TRIPPED and s.cause == safety_checks.CAUSE_NODE_LOST


def test_following_error_is_armed_after_the_delay_and_needs_persistence():
    fe = CFG.following_error
    rig = Rig().engage()
    big = 2.0 * fe["limits"]["e_q"]
    for _ in range(fe["arm_delay_frames"] - 2):
        assert rig.frame(err__e_q=big)[0].state == State.ENGAGED  # the engage transient is not judged
    rig.run(5)
    states = [rig.frame(err__e_q=big)[0] for _ in range(fe["persistence"])]
    assert all(s.state == State.ENGAGED for s in states[:-1])
    assert states[-1].state == State.TRIPPED and states[-1].cause == safety_checks.CAUSE_FOLLOWING_ERROR
    assert states[-1].signal == "err.e_q"


def test_rate_monitor():
    rig = Rig().engage()
    for d in np.arange(9.0, 31.0, 2.0):  # 200 deg/s: inside the 300 deg/s malfunction monitor and +-35 deg
        assert rig.frame(cmd__direct_lift_flap=d * DEG)[0].state == State.ENGAGED
    for d in np.arange(31.0, 8.0, -2.0):
        rig.frame(cmd__direct_lift_flap=d * DEG)
    rig.frame(cmd__direct_lift_flap=9.0 * DEG)
    s = rig.frame(cmd__direct_lift_flap=13.0 * DEG)[0]  # 400 deg/s > 300 deg/s
    assert s.state == State.TRIPPED and s.cause == safety_checks.CAUSE_RATE_LIMIT and s.signal == "cmd.direct_lift_flap"
    assert s.value == pytest.approx(4.0 * DEG / DT)


def test_configured_monitor_and_preselected_combination(tmp_path):
    def edit(d):
        d["monitors"] = [m for m in d["monitors"] if "rate_max" not in m]  # steps below, not malfunctions
        d["monitors"].append(
            {"signal": "tifs.n_y", "min": {"value": -0.2, "unit": "g"}, "max": {"value": 0.2, "unit": "g"}}
        )
        d["combinations"] = [
            {
                "name": "dlf_and_sfs",
                "norm": "rss",
                "max": 1.0,
                "terms": [
                    {"signal": "cmd.direct_lift_flap", "scale": {"value": 30.0, "unit": "deg"}},
                    {"signal": "cmd.side_force_surface", "scale": {"value": 20.0, "unit": "deg"}},
                ],
            }
        ]

    cfg = safety_config.load_config(_config_file(tmp_path, edit))
    rig = Rig(cfg).engage()
    assert rig.frame(cmd__side_force_surface=10.0 * DEG)[0].state == State.ENGAGED  # rss(.3, .5) < 1
    rig.frame(cmd__side_force_surface=18.0 * DEG)
    s = rig.frame(cmd__side_force_surface=19.0 * DEG, cmd__direct_lift_flap=12.0 * DEG)[0]
    assert s.state == State.TRIPPED and s.signal == "combination.dlf_and_sfs"
    assert s.value == pytest.approx(math.hypot(12 / 30, 19 / 20))
    rig = Rig(cfg).engage()
    rig.frame(tifs__n_y=0.1)
    s = rig.frame(tifs__n_y=0.25)[0]
    assert s.state == State.TRIPPED and s.signal == "tifs.n_y" and s.limit == pytest.approx(0.2)


@pytest.mark.parametrize(
    "edit, match",
    [
        (
            lambda d: d["monitors"].append({"signal": "tifs.no_such", "max": {"value": 1, "unit": "1"}}),
            "patch-panel signal",
        ),
        (lambda d: d["monitors"].append({"signal": "tifs.q", "max": {"value": 1, "unit": "m"}}), "angular_rate unit"),
        (lambda d: d["builtin"].pop("stall"), "builtin.stall"),
        (lambda d: d["builtin"].update(flutter={"enabled": True}), "one of"),
        (lambda d: d["inputs"].pop("air"), "an inputs entry for 'air'"),
        (lambda d: d["engage"]["hinge_moment_fraction"].update(value=1.5), "hinge_moment_fraction"),
        (lambda d: d["stations"].update(engage=["pilot"]), "stations"),
    ],
)
def test_bad_config_is_a_one_line_error(tmp_path, edit, match):
    with pytest.raises(ConfigError, match=match) as exc:
        safety.SafetyTrip(_config_file(tmp_path, edit))
    assert "\n" not in str(exc.value)


def test_ensemble_members_trip_independently():
    rig = Rig(batch_shape=(3,))
    rig.run(3)
    rig.trip.request_engage(0, "rig")
    rig.frame()
    assert np.all(rig.trip.state == State.ENGAGED)
    s, e, sv = rig.frame(cmd__elevator=np.array([0.0, 14.0, 0.0]) * DEG)
    assert s.state.tolist() == [State.ENGAGED, State.TRIPPED, State.ENGAGED]
    assert e.engage.tolist() == [True, False, True] and sv.vss_engaged.tolist() == [True, False, True]
    assert s.signal.tolist() == ["", "cmd.elevator", ""]
    assert [r.signal for r in rig.trip.trip_log] == ["cmd.elevator"]
    rig.trip.dump("rig", members=2)
    s = rig.frame()[0]
    assert s.state.tolist() == [State.ENGAGED, State.TRIPPED, State.TRIPPED]
    assert s.cause.tolist() == [0, safety_checks.CAUSE_LIMIT, safety_checks.CAUSE_DUMP]


def test_initialize_is_power_up():
    rig = Rig().engage()
    rig.frame(cmd__elevator=14.0 * DEG)
    rig.trip.initialize()
    assert rig.trip.state == State.DISENGAGED and rig.trip.trip_log == [] and rig.trip.sequence == 0


def test_state_is_a_dataclass_free_of_aliasing():
    """The records the block returns are fresh objects: changing one does not change the block."""
    rig = Rig().engage()
    s, e, _ = rig.frame()
    s2 = dataclasses.replace(s, state=2)
    assert rig.trip.state == State.ENGAGED and s2.state == 2
