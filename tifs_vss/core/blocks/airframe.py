"""The TIFS plant block: the C-131H airframe flying through the air, for the graph and the batch simulator.

``Airframe(config).reset(trim)``; every frame k, :meth:`Airframe.output` gives x_p[k] with its sensors and the gust
of frame k (docs/architecture.md step 0), and :meth:`Airframe.step` integrates x_p[k] -> x_p[k+1] by RK4 with
servo[k] held (step 8). Accelerometers at c.g. and pilot station, eq. (4.5); thrust from the servo emulation or
the static fit (3.21). No ground model; everything broadcasts over an ensemble.
Order of effects, faults and divergence: docs/physics.md.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..contract import signals
from ..contract.values import scalar_or_array
from ..physics import atmosphere
from ..physics.aircraft import AircraftModel, load_aircraft
from ..physics.rigid_body import FlightDynamics, Gust, nan_state
from ..physics.trim import TrimResult

SURFACE_CHANNELS = signals.SERVO_CHANNELS  # elevator ... gear, the ServoStates channels


@dataclass
class PlantTruth:
    """What the plant knows that the sensors do not: for diagnostics, tests and the sensors (SI)."""

    gust: Any  # the GustEstimate (or Gust) latched for the frame, or None
    controls: dict[str, Any]  # surface positions held [rad, gear 1]
    thrust: Any  # [N]
    coefficients: dict[str, Any]
    force_body: np.ndarray  # aerodynamic + thrust force [N], body axes
    moment_body: np.ndarray  # about the c.g. [N m]


class Airframe:
    """The TIFS airframe (config/tifs.yaml by default); see docs/physics.md for the frame protocol."""

    def __init__(
        self,
        config: str | AircraftModel = "tifs.yaml",
        *,
        dt: float = 0.01,
        equations: str = "full",
        sensors: Any = None,
        turbulence: Any = None,
        cg=None,
    ):
        self.aircraft = config if isinstance(config, AircraftModel) else load_aircraft(config)
        if cg is not None:
            self.aircraft = self.aircraft.with_cg(cg)
        if not (dt > 0 and math.isfinite(dt)):
            raise ValueError(f"dt = {dt!r}: expected a finite frame period > 0 s")
        self.dt = float(dt)
        self.equations = equations
        self.sensors = sensors
        self.turbulence = turbulence
        self.dynamics: FlightDynamics | None = None
        self.x: np.ndarray | None = None
        self.input_faults = 0  # frames with a non-finite or missing servo input
        self.last_faults: list[str] = []  # the channels of the last such frame
        self.diverged = False
        self.truth: PlantTruth | None = None

    # -- state -------------------------------------------------------------------------------------------
    def reset(self, trim_state, controls: Mapping[str, Any] | None = None, thrust=None, frame: int = 0) -> None:
        """Start at a trim (TrimResult), or at an AircraftState record with ``controls`` (and ``thrust``).

        The run's origin (north = east = down = 0) is the start point; altitude is pressure altitude.
        """
        if isinstance(trim_state, TrimResult):
            altitude = trim_state.condition.altitude
            self.dynamics = FlightDynamics(self.aircraft, self.equations, altitude_origin=altitude)
            self.x = self.dynamics.from_full(trim_state.x)
            self.controls = dict(trim_state.controls)
            self.thrust = thrust  # None: the static fit, which is the trim thrust at the trim
        else:
            rec = trim_state
            altitude = np.asarray(rec.altitude, dtype=float) + np.asarray(rec.down, dtype=float)
            self.dynamics = FlightDynamics(self.aircraft, self.equations, altitude_origin=float(np.mean(altitude)))
            self.x = self.dynamics.state_from_record(rec)
            if controls is None:
                raise ValueError("reset from an AircraftState needs the surface positions (controls)")
            base = self.aircraft.default_controls()
            base.update(controls)
            self.controls = base
            self.thrust = thrust
        self.frame = frame
        self.time = frame * self.dt
        self.input_faults = 0
        self.diverged = False
        self._gust = None
        if self.sensors is not None and hasattr(self.sensors, "reset"):
            self.sensors.reset()
        if self.turbulence is not None and hasattr(self.turbulence, "reset"):
            self.turbulence.reset()

    def _airspeed(self):
        return self.dynamics.airspeed_altitude(self.x)[0]

    def _altitude(self):
        return self.dynamics.airspeed_altitude(self.x)[1]

    @property
    def state(self) -> np.ndarray:
        """The state vector x_p[k] (full set: north, east, down, u, v, w, p, q, r, phi, theta, psi)."""
        return self.dynamics.to_full(self.x)

    # -- frame protocol ----------------------------------------------------------------------------------
    def output(self, frame: int, t: float, gust=None):
        """(AircraftState, AirData) of frame k at x_p[k]; latches the gust of frame k (docs/physics.md)."""
        self._require_reset()
        self.frame, self.time = frame, t
        if gust is None and self.turbulence is not None:
            airspeed, altitude = self.dynamics.airspeed_altitude(self.x)  # still air: the gust is not latched yet
            gust = self.turbulence.step(self.dt, airspeed, altitude, frame=frame, stamp=t)
        self._gust = gust
        g = _as_gust(gust)
        ev = self.dynamics.evaluate(self.x, self.controls, g, self.thrust)
        state = self.dynamics.state_record(self.x, self.controls, g, self.thrust, frame=frame, stamp=t, ev=ev)
        state.reference = signals.AircraftState.REFERENCE_TIFS_CG
        state.frame_id = "tifs/body_frd"
        if self.diverged:
            state = nan_state(state)
        self.truth = PlantTruth(
            gust=gust,
            controls=dict(self.controls),
            thrust=ev.aero.thrust,
            coefficients=dict(ev.aero.coefficients),
            force_body=ev.aero.force_body,
            moment_body=ev.aero.moment_body,
        )
        return state, self._air_data(state, gust, frame, t)

    def _air_data(self, state, gust, frame, t):
        if self.sensors is not None:
            return self.sensors.step(self.dt, state, gust)
        d = atmosphere.air_data(state.airspeed, state.altitude)
        return signals.AirData(
            stamp=t,
            frame=frame,
            alpha_vane=state.alpha,
            beta_vane=state.beta,
            **{k: v for k, v in d.items() if k not in ("density", "dynamic_pressure")},
        )

    def step(self, dt: float, servo, gust=None) -> None:
        """Integrate x_p[k] -> x_p[k+1] over ``dt`` with the servo positions and thrust of ``servo`` held."""
        self._require_reset()
        if not (dt > 0 and math.isfinite(dt)):
            raise ValueError(f"dt = {dt!r}: expected a finite time step > 0 s")
        self._latch_servos(servo)
        g = _as_gust(gust if gust is not None else self._gust)
        if self.diverged:
            return
        x_next = self.dynamics.step(self.x, dt, self.controls, g, self.thrust)
        if not np.all(np.isfinite(x_next)):
            self.diverged = True
            return
        self.x = x_next
        self.time += dt

    def _latch_servos(self, servo) -> None:
        if self._latch_scalar(servo):
            return
        faults = []
        for name in self.aircraft.control_names:
            if isinstance(servo, Mapping):
                value = servo.get(name, math.nan)
            else:
                ch = getattr(servo, name, None)
                value = math.nan if ch is None else ch.position
            value = np.asarray(value, dtype=float)
            good = np.isfinite(value)
            if not np.all(good):
                faults.append(name)
            self.controls[name] = scalar_or_array(np.where(good, value, self.controls[name]), float)
        thrust = servo.get("thrust", math.nan) if isinstance(servo, Mapping) else getattr(servo, "thrust", math.nan)
        thrust = np.asarray(thrust, dtype=float)
        if np.any(np.isinf(thrust)):
            faults.append("thrust")
            thrust = np.where(np.isinf(thrust), np.nan, thrust)
        if np.all(np.isfinite(thrust)):
            self.thrust = scalar_or_array(thrust, float)
        elif not np.any(np.isfinite(thrust)):
            self.thrust = None  # NaN: the static fit, evaluated with the airspeed of every integration stage
        else:
            static = self.aircraft.thrust(self.controls, self._airspeed(), self._altitude())
            self.thrust = scalar_or_array(np.where(np.isfinite(thrust), thrust, static), float)
        self.last_faults = faults
        if faults:
            self.input_faults += 1

    def _latch_scalar(self, servo) -> bool:
        """_latch_servos for one airplane's floats (no numpy); False if any value is an array."""
        mapping = isinstance(servo, Mapping)
        values = []
        for name in self.aircraft.control_names:
            if mapping:
                value = servo.get(name, math.nan)
            else:
                ch = getattr(servo, name, None)
                value = math.nan if ch is None else ch.position
            if not isinstance(value, (float, int)) or isinstance(self.controls[name], np.ndarray):
                return False
            values.append(value)
        thrust = servo.get("thrust", math.nan) if mapping else getattr(servo, "thrust", math.nan)
        if not isinstance(thrust, (float, int)):
            return False
        faults = []
        for name, value in zip(self.aircraft.control_names, values, strict=True):
            if math.isfinite(value):
                self.controls[name] = float(value)
            else:
                faults.append(name)
        thrust = float(thrust)
        if math.isinf(thrust):
            faults.append("thrust")
            thrust = math.nan
        self.thrust = thrust if math.isfinite(thrust) else None
        self.last_faults = faults
        if faults:
            self.input_faults += 1
        return True

    def _require_reset(self):
        if self.x is None:
            raise RuntimeError("Airframe.reset(trim) must come first")


def _as_gust(g):
    if g is None or isinstance(g, Gust):
        return g
    return Gust.from_record(g)
