"""The model computer: the simulated airplane's equations of motion, driven by the evaluation pilot (through the
feel system) and by automatic test inputs, with an optional gust input (AFFDL-TR-72-39 Sections 2.3 to 2.5).

The model is any aircraft file (config/models/*.yaml), on the full or the small-angle equations (Section 2.1).
Each frame it outputs the model at its own c.g. and at the TIFS c.g. (eqs. 4.5, 4.10 to 4.15), the input of model
following (docs/architecture.md step 4). Disengaged it tracks the TIFS; engaged, it starts in its own trim from
the TIFS state, computed ahead of the engage (Section 2.5). Order of effects and engagement: docs/physics.md.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from ..contract import signals
from ..contract.values import scalar_or_array
from ..physics import transforms
from ..physics.aircraft import AircraftModel, load_aircraft
from ..physics.rigid_body import FlightDynamics, Gust, nan_state
from ..physics.trim import FlightCondition, TrimError, TrimResult, trim

# The engagement trim's lead before the requested frame, and its refresh while the request stays pending [s]:
# the lead lets a real-time chain catch up on the trim's frame before the safety trip's engage decision.
ENGAGEMENT_TRIM_LEAD = 0.1
ENGAGEMENT_TRIM_REFRESH = 1.0


class ModelComputer:
    """The model aircraft block (docs/physics.md)."""

    def __init__(
        self,
        model: str | AircraftModel = "models/bomber_table_3_1.yaml",
        *,
        equations: str = "full",
        tifs: str | AircraftModel = "tifs.yaml",
        r_bar=None,
        exact_transform: bool = True,
        controls: str = "absolute",
    ):
        self.aircraft = model if isinstance(model, AircraftModel) else load_aircraft(model)
        if self.aircraft.model is None:
            raise ValueError(f"{self.aircraft.file}: a model file needs a 'model' section (inputs, held)")
        if controls not in ("absolute", "incremental"):
            raise ValueError(f"controls {controls!r}: expected 'absolute' or 'incremental'")
        self.controls_mode = controls
        self.equations = equations
        tifs_ac = tifs if isinstance(tifs, AircraftModel) else load_aircraft(tifs)
        if r_bar is None:
            r_bar = self.aircraft.pilot_from_cg - tifs_ac.pilot_from_cg
        self.r_bar = np.asarray(r_bar, dtype=float)
        self.exact_transform = exact_transform
        self.dynamics: FlightDynamics | None = None
        self.x: np.ndarray | None = None
        self.trim_controls: dict[str, float] = self.aircraft.default_controls()
        self.engaged = False
        self.diverged = False
        self.last_trim: TrimResult | None = None
        self.prepared: tuple[int, TrimResult | None] | None = None  # (frame, engagement trim), ahead
        self.held_values: dict[str, float] = {
            n: v for n, v in self.aircraft.model.held.items() if v != "trim"
        }  # completed at engagement

    # -- initialization ----------------------------------------------------------------------------------
    def reset(self, initial, controls: dict[str, float] | None = None) -> None:
        """Start at a model trim (TrimResult) or at an AircraftState of the model c.g. with its trim controls."""
        if isinstance(initial, TrimResult):
            self.dynamics = FlightDynamics(self.aircraft, self.equations, initial.condition.altitude)
            self.x = self.dynamics.from_full(initial.x)
            self.trim_controls = dict(initial.controls)
            self.last_trim = initial
            self.held_values = {n: initial.controls[n] for n in self.aircraft.model.held}
        else:
            alt = float(np.mean(np.asarray(initial.altitude) + np.asarray(initial.down)))
            self.dynamics = FlightDynamics(self.aircraft, self.equations, alt)
            self.x = self.dynamics.state_from_record(initial)
            if controls is not None:
                self.trim_controls = {**self.aircraft.default_controls(), **controls}
        self.engaged = True
        self.diverged = False

    def _tifs_to_model_cg(self, tifs_state):
        """The TIFS state moved to the model c.g. (the inverse transform: the model c.g. is at -r_bar)."""
        return transforms.model_to_tifs_cg(tifs_state, -self.r_bar, reference=signals.AircraftState.REFERENCE_MODEL_CG)

    def track(self, tifs_state) -> None:
        """Follow the TIFS while disengaged: the state is the TIFS state at the model c.g., not integrated."""
        rec = self._tifs_to_model_cg(tifs_state)
        alt = float(np.mean(np.asarray(rec.altitude) + np.asarray(rec.down)))
        if self.dynamics is None or abs(self.dynamics.altitude_origin - alt) > 1e-9:
            self.dynamics = FlightDynamics(self.aircraft, self.equations, alt)
        self.x = self.dynamics.state_from_record(rec)
        self.engaged = False

    def _held_at_engagement(self, tifs_controls: dict | None) -> dict[str, float]:
        hold = {}
        for n, v in self.aircraft.model.held.items():
            hold[n] = v if v != "trim" else float((tifs_controls or {}).get(n, self.aircraft.default_controls()[n]))
        return hold

    def _engagement_condition(self, tifs_state, hold: dict[str, float]) -> FlightCondition:
        rec = self._tifs_to_model_cg(tifs_state)
        return FlightCondition(
            altitude=float(rec.altitude),
            airspeed=float(rec.airspeed),
            airspeed_kind="tas",
            gamma=float(rec.gamma),
            name="engagement",
            fixed={n: v for n, v in hold.items() if n not in self.aircraft.configuration_controls},
            configuration={n: v for n, v in hold.items() if n in self.aircraft.configuration_controls},
        )

    def _engagement_trim(self, cond: FlightCondition) -> TrimResult | None:
        try:
            res = trim(self.aircraft, cond, equations=self.equations)
        except TrimError:
            return None
        return res if res.converged else None

    def prepare_engagement(self, tifs_state, *, frame: int = 0, tifs_controls: dict | None = None) -> None:
        """The engagement trim of :meth:`initialize_from`, computed ahead from this TIFS state (docs/physics.md)."""
        cond = self._engagement_condition(tifs_state, self._held_at_engagement(tifs_controls))
        self.prepared = (frame, self._engagement_trim(cond))

    def _track_request(self, dt: float, frame: int, engage_frame: int, tifs_state, tifs_controls) -> None:
        """While disengaged: prepare, refresh or drop the engagement trim for a pending request (docs/physics.md)."""
        if engage_frame < 0:
            self.prepared = None
        elif _trim_due(dt, frame, engage_frame, self.prepared):
            self.prepare_engagement(tifs_state, frame=frame, tifs_controls=tifs_controls)

    def initialize_from(self, tifs_state, *, retrim: bool = True, tifs_controls: dict | None = None) -> None:
        """Smooth engagement (docs/physics.md, step 1): the model at the TIFS's flight condition, in its own trim.

        ``tifs_controls`` [SI by TIFS control name] give the values of the controls the model file holds at
        ``trim`` (the identity model holds the DLF, SFS, Fowler flap and gear where the TIFS has them); without
        them those controls are held at zero (gear up). A trim of :meth:`prepare_engagement` is used (and
        consumed) in place of one at this state's flight condition."""
        self.track(tifs_state)
        self.engaged = True
        self.diverged = False
        hold = self._held_at_engagement(tifs_controls)
        self.held_values = hold
        if not retrim:
            self.prepared = None
            return
        if self.prepared is not None:
            res = self.prepared[1]
        else:
            res = self._engagement_trim(self._engagement_condition(tifs_state, hold))
        self.prepared = None
        if res is None:
            return  # keep the tracked state and the previous trim controls: the model departs, visibly
        self.last_trim = res
        self.trim_controls = dict(res.controls)
        x = res.x.copy()
        xt = self.dynamics.to_full(self.x)
        x[0:3] = xt[0:3]
        x[11] = xt[11]  # position and heading from the TIFS; alpha, beta, theta, phi, rates from the model trim
        self.x = self.dynamics.from_full(x)

    # -- the frame ---------------------------------------------------------------------------------------
    def model_controls(self, pilot=None, auto=None) -> dict[str, Any]:
        """u_m (docs/physics.md, step 2) [SI by control name]."""
        u = dict(self.trim_controls)
        inputs = self.aircraft.model.inputs
        incremental = self.controls_mode == "incremental"
        for field, cname in inputs.items():
            if pilot is not None:
                v = getattr(pilot, field, math.nan)
                base = self.trim_controls[cname]
                if type(v) is float and type(base) is float and not math.isinf(v):  # one airplane: no numpy
                    u[cname] = base + (0.0 if v != v else v) if incremental else (v if math.isfinite(v) else base)
                else:
                    v = np.asarray(v, dtype=float)
                    if incremental:
                        u[cname] = scalar_or_array(base + np.nan_to_num(v, nan=0.0), float)
                    else:
                        u[cname] = scalar_or_array(np.where(np.isfinite(v), v, base), float)
            if auto is not None:
                a = getattr(auto, field, math.nan)
                if type(a) is float and type(u[cname]) is float and not math.isinf(a):
                    u[cname] = u[cname] + (0.0 if a != a else a)
                else:
                    a = np.asarray(a, dtype=float)
                    u[cname] = scalar_or_array(np.asarray(u[cname]) + np.nan_to_num(a, nan=0.0), float)
        for cname, v in self.held_values.items():
            u[cname] = v
        return u

    def step(
        self,
        dt: float,
        pilot=None,
        auto=None,
        gust=None,
        *,
        frame: int = 0,
        stamp: float = math.nan,
        engaged: bool = True,
        tifs_state=None,
        tifs_controls: dict | None = None,
        engage_frame: int = -1,
    ):
        """(model state at its c.g., model state at the TIFS c.g.) of frame k; then integrate to k+1.

        ``engage_frame``: the frame a pending engage request is for (vss[k-1]; -1: none), for the
        engagement trim computed ahead (docs/physics.md, step 1)."""
        if not (dt > 0 and math.isfinite(dt)):
            raise ValueError(f"dt = {dt!r}: expected a finite time step > 0 s")
        if not engaged:
            if tifs_state is None:
                raise ValueError("a disengaged model computer tracks the TIFS: tifs_state is required")
            self._track_request(dt, frame, engage_frame, tifs_state, tifs_controls)
            self.track(tifs_state)
            ref = signals.AircraftState
            model = self._tifs_to_model_cg(tifs_state)
            model = dataclasses.replace(model, frame=frame, stamp=stamp, frame_id="model")
            at_tcg = dataclasses.replace(
                tifs_state, frame=frame, stamp=stamp, reference=ref.REFERENCE_MODEL_AT_TIFS_CG, frame_id="tifs/body_frd"
            )
            self.controls = self.model_controls(pilot, auto)
            return model, at_tcg
        if not self.engaged:
            if tifs_state is None:
                raise ValueError("engaging needs the TIFS state to initialize from")
            self.initialize_from(tifs_state, tifs_controls=tifs_controls)
        if self.x is None:
            raise RuntimeError("ModelComputer.reset or initialize_from must come first")
        u = self.model_controls(pilot, auto)
        g = None if gust is None else (gust if isinstance(gust, Gust) else Gust.from_record(gust))
        ev = self.dynamics.evaluate(self.x, u, g)
        ref = signals.AircraftState
        model = self.dynamics.state_record(
            self.x, u, g, frame=frame, stamp=stamp, reference=ref.REFERENCE_MODEL_CG, frame_id="model", ev=ev
        )
        if self.diverged:
            model = nan_state(model)
        at_tcg = transforms.model_to_tifs_cg(model, self.r_bar, exact=self.exact_transform)
        at_tcg.frame_id = "tifs/body_frd"
        if not self.diverged:
            x_next = self.dynamics.step(self.x, dt, u, g)
            if np.all(np.isfinite(x_next)):
                self.x = x_next
            else:
                self.diverged = True
        self.controls = u
        return model, at_tcg


def _trim_due(dt: float, frame: int, engage_frame: int, prepared: tuple | None) -> bool:
    """Frame ``frame`` prepares the engagement trim for a request pending for ``engage_frame`` (docs/physics.md)."""
    if frame < engage_frame - round(ENGAGEMENT_TRIM_LEAD / dt):
        return False
    return prepared is None or frame - prepared[0] >= round(ENGAGEMENT_TRIM_REFRESH / dt)


# ---------------------------------------------------------------------------------------------------------
# Ensembles: one model computer, each member engaging on its own frame
# ---------------------------------------------------------------------------------------------------------
def member_record(record: Any, i: Any) -> Any:
    """The record of ensemble member ``i``: every array field indexed (scalars and strings as they are)."""
    changes = {}
    for f in dataclasses.fields(record):
        v = getattr(record, f.name)
        if dataclasses.is_dataclass(v):
            changes[f.name] = member_record(v, i)
        elif isinstance(v, np.ndarray) and v.ndim:
            item = v[i]
            changes[f.name] = item.item() if isinstance(item, np.generic) else item
    return dataclasses.replace(record, **changes)


def _record_key(record: Any) -> bytes:
    """Every numeric field of a single run's record, as bytes: equal keys, equal records."""
    values = [getattr(record, f.name) for f in dataclasses.fields(record)]
    return np.array([v for v in values if isinstance(v, (int, float))], dtype=float).tobytes()


def _merge_records(mask: np.ndarray, a: Any, b: Any) -> Any:
    """``a`` where ``mask`` else ``b``, field by field (records of one type; non-numeric fields from ``a``)."""
    changes = {}
    for f in dataclasses.fields(a):
        va, vb = getattr(a, f.name), getattr(b, f.name)
        if isinstance(va, (float, int, np.ndarray)) and not isinstance(va, bool) and f.name not in ("frame", "stamp"):
            changes[f.name] = np.where(mask, va, vb)
    return dataclasses.replace(a, **changes)


class EnsembleModelComputer:
    """The model computer for an ensemble: each member engages on its own frame, from its own TIFS state.

    :class:`~.model_computer.ModelComputer` integrates and outputs any number of members at once, but its
    engagement (the trim at the TIFS's flight condition, :meth:`~.ModelComputer.initialize_from`) is for one
    airplane, and it is engaged or not as a whole. This adapter keeps one vectorized computer for the engaged
    members and one for tracking the TIFS; on a member's first engaged frame it initializes that member with
    a scalar computer exactly as a single run does and writes the result into the vectorized state. Outputs
    are merged per member: engaged members from the model, the others tracking the TIFS (as a single run's
    model computer does while the VSS is disengaged or tripped).
    """

    def __init__(self, make: Callable[[], ModelComputer], batch_shape: tuple[int, ...]):
        self.batch_shape = tuple(batch_shape)
        self.model = make()
        self.tracker = make()
        self._make = make
        self._scalar: ModelComputer | None = None
        self.engaged = np.zeros(self.batch_shape, dtype=bool)
        self.diverged = False
        self._started = False
        self._prepared: dict[tuple, tuple] = {}  # member index -> its engagement trim, ahead

    def reset(self) -> None:
        """Every member disengaged: the next engaged frame initializes it again."""
        self.engaged = np.zeros(self.batch_shape, dtype=bool)
        self._started = False
        self._prepared = {}
        self.model.engaged = False

    def _scalar_computer(self) -> ModelComputer:
        if self._scalar is None:
            self._scalar = self._make()
        return self._scalar

    def _prepare(self, dt: float, frame: int, requests: np.ndarray, tifs_state: Any, tifs_controls: Mapping) -> None:
        """The engagement trims of the members with a pending request (``requests``: the frame each is for, -1:
        none), as a single run prepares its own; members in the same TIFS state share one."""
        done: dict[bytes, tuple] = {}
        for idx in zip(*np.nonzero(requests >= 0), strict=True):
            if not _trim_due(dt, frame, int(requests[idx]), self._prepared.get(idx)):
                continue
            rec = member_record(tifs_state, idx)
            key = _record_key(rec)
            if key not in done:
                one = self._scalar_computer()
                one.prepare_engagement(rec, frame=frame, tifs_controls=dict(tifs_controls))
                done[key] = one.prepared
            self._prepared[idx] = done[key]

    def _initialize(self, members: np.ndarray, tifs_state: Any, tifs_controls: Mapping[str, float]) -> None:
        mc = self.model
        if not self._started:
            mc.track(tifs_state)  # dynamics and a state for every member; the engaging ones are replaced below
            mc.trim_controls = {n: np.broadcast_to(np.asarray(v, float), self.batch_shape).copy() for n, v in
                                mc.trim_controls.items()}  # fmt: skip
            self._started = True
        full = mc.dynamics.to_full(mc.x).copy()
        origin = mc.dynamics.altitude_origin
        held: dict[str, Any] = {}
        done: dict[tuple, tuple] = {}  # members in the same TIFS state share one trim (25 ms each)
        for idx in zip(*np.nonzero(members), strict=True):
            rec = member_record(tifs_state, idx)
            prepared = self._prepared.pop(idx, None)
            key = (_record_key(rec), id(prepared))
            if key not in done:
                one = self._scalar_computer()
                one.engaged = False
                one.prepared = prepared
                one.initialize_from(rec, tifs_controls=dict(tifs_controls))
                x = one.dynamics.to_full(one.x).copy()
                done[key] = (x, one.dynamics.altitude_origin - x[2], dict(one.trim_controls), dict(one.held_values))
            x, altitude, trim_controls, held_values = done[key]
            full[idx] = x
            full[idx + (2,)] = origin - altitude
            for n, v in trim_controls.items():
                mc.trim_controls[n][idx] = v
            for n, v in held_values.items():
                held.setdefault(
                    n, np.broadcast_to(np.asarray(mc.held_values.get(n, v), float), self.batch_shape).copy()
                )
                held[n][idx] = v
        mc.held_values.update(held)
        mc.x = mc.dynamics.from_full(full)
        mc.engaged = True

    def step(
        self, dt: float, pilot=None, auto=None, gust=None, *, frame: int = 0, stamp: float = math.nan,
        engaged: Any = False, tifs_state=None, tifs_controls: Mapping[str, float] | None = None,
        engage_frame: Any = -1,
    ) -> tuple[Any, Any]:  # fmt: skip
        """As :meth:`.ModelComputer.step`, with ``engaged`` and ``engage_frame`` per member."""
        e = np.broadcast_to(np.asarray(engaged, dtype=bool), self.batch_shape)
        requests = np.where(e, -1, np.broadcast_to(np.asarray(engage_frame, dtype=np.int64), self.batch_shape))
        for idx in [i for i in self._prepared if requests[i] < 0 and not e[i]]:
            del self._prepared[idx]  # neither pending nor engaging: the request is gone
        if np.any(requests >= 0):
            self._prepare(dt, frame, requests, tifs_state, tifs_controls or {})
        new = e & ~self.engaged
        if new.any():
            self._initialize(new, tifs_state, tifs_controls or {})
        self.engaged = e.copy()
        if not e.any():
            return self.tracker.step(dt, pilot, auto, gust, frame=frame, stamp=stamp, engaged=False,
                                     tifs_state=tifs_state)  # fmt: skip
        model, at_tcg = self.model.step(dt, pilot, auto, gust, frame=frame, stamp=stamp, engaged=True)
        self.diverged = self.model.diverged
        if e.all():
            return model, at_tcg
        t_model, t_tcg = self.tracker.step(dt, pilot, auto, gust, frame=frame, stamp=stamp, engaged=False,
                                           tifs_state=tifs_state)  # fmt: skip
        return _merge_records(e, model, t_model), _merge_records(e, at_tcg, t_tcg)
