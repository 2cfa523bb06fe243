"""A synthetic, seeded flight for the data-system tests: model responses with known modes, and a TIFS that
follows the model with a known delay and gain, in known turbulence.

The model's short-period angle-of-attack response to the automatic elevator step (t = 1 s, like Figure 5.1)
is a second-order step response with ``ALPHA_OMEGA_N`` and ``ALPHA_ZETA`` (heavily damped: the maximum-slope
method); its sideslip after the rudder doublet (t = 6 s, like Figure 5.5) is a lightly damped Dutch roll with
``DR_OMEGA_N`` and ``DR_ZETA`` (logarithmic decrement). The TIFS signals are the model's delayed by
``TIFS_DELAY`` and scaled by ``TIFS_GAIN``, plus the response to a first-order-filtered gust, alleviated by
``alleviation`` (0: none, 1: total). Everything is closed form or seeded, so the tests know the answers.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import signal as sps

from tifs_vss.core.contract import signals
from tifs_vss.core.data.analysis import second_order_step

DT = 0.01  # [s], 100 Hz frames (Section VIII)
ALPHA_OMEGA_N, ALPHA_ZETA = 2.5, 0.8  # [rad/s], [1]
DR_OMEGA_N, DR_ZETA = 1.8, 0.08  # [rad/s], [1]
TIFS_DELAY, TIFS_GAIN = 0.08, 0.97  # [s], [1]
STEP_TIME, STEP_HOLD, STEP_ALPHA = 1.0, 4.0, math.radians(2.0)  # elevator step [s], held [s], alpha change [rad]
DOUBLET_TIME, DOUBLET_WIDTH, DOUBLET_BETA = 6.0, 0.5, math.radians(1.0)
V_TRUE = 135 * 0.514444 * 1.16  # [m/s], 135 KIAS at 10,000 ft (Section 5.3 flight condition)
G0 = 9.80665


class SyntheticFlight:
    """Frames 0..n-1 of a synthetic flight; :meth:`records` gives every patch-panel record of frame k."""

    def __init__(self, duration: float = 12.0, seed: int = 7, alleviation: float = 0.0, gust_sigma_deg: float = 0.2):
        self.n = int(round(duration / DT))
        t = np.arange(self.n) * DT
        self.t = t
        rng = np.random.default_rng([seed, 11])
        # gust: first-order (Dryden-like) filtered white noise, corner 1.5 rad/s
        tau = 1 / 1.5
        b, a = [DT / tau], [1, DT / tau - 1]
        white = rng.standard_normal(self.n)
        g = sps.lfilter(b, a, white)
        self.alpha_g = np.radians(gust_sigma_deg) * g / max(np.std(g), 1e-12)
        self.beta_g = np.roll(self.alpha_g, 137)
        # model: short period (alpha step response) and Dutch roll (beta after a doublet)
        alpha0, theta0 = math.radians(4.0), math.radians(4.5)
        s = second_order_step(t - STEP_TIME, ALPHA_OMEGA_N, ALPHA_ZETA) - second_order_step(
            t - STEP_TIME - STEP_HOLD, ALPHA_OMEGA_N, ALPHA_ZETA
        )
        self.m_alpha = alpha0 + STEP_ALPHA * s
        t_theta2 = 1.2
        self.m_alpha_dot = np.gradient(self.m_alpha, DT)
        self.m_gamma_dot = (self.m_alpha - alpha0) / t_theta2
        self.m_q = self.m_alpha_dot + self.m_gamma_dot
        self.m_theta = theta0 + np.cumsum(self.m_q) * DT
        self.m_gamma = self.m_theta - self.m_alpha
        self.m_nz = -1.0 - V_TRUE * self.m_gamma_dot / G0
        self.m_vdot = -G0 * np.sin(self.m_gamma - self.m_gamma[0])
        up = second_order_step(t - DOUBLET_TIME, DR_OMEGA_N, DR_ZETA) * (t >= DOUBLET_TIME)
        down = second_order_step(t - DOUBLET_TIME - DOUBLET_WIDTH, DR_OMEGA_N, DR_ZETA) * (
            t >= DOUBLET_TIME + DOUBLET_WIDTH
        )
        end = second_order_step(t - DOUBLET_TIME - 2 * DOUBLET_WIDTH, DR_OMEGA_N, DR_ZETA) * (
            t >= DOUBLET_TIME + 2 * DOUBLET_WIDTH
        )
        self.m_beta = DOUBLET_BETA * (up - 2 * down + end)
        self.m_r = -np.gradient(self.m_beta, DT)
        self.m_p = 0.4 * self.m_r
        self.m_phi = np.cumsum(self.m_p) * DT
        self.m_ny = -0.5 * self.m_beta
        self.rudder = np.radians(5.0) * (
            ((t >= DOUBLET_TIME) & (t < DOUBLET_TIME + DOUBLET_WIDTH)).astype(float)
            - ((t >= DOUBLET_TIME + DOUBLET_WIDTH) & (t < DOUBLET_TIME + 2 * DOUBLET_WIDTH))
        )
        self.elevator = np.where((t >= STEP_TIME) & (t < STEP_TIME + STEP_HOLD), -math.radians(3.0), 0.0)
        # TIFS: the model delayed and scaled, plus the (alleviated) gust response
        k = 1.0 - alleviation
        self.t_alpha = self._follow(self.m_alpha, alpha0) + k * self.alpha_g
        self.t_q = self._follow(self.m_q, 0.0)
        self.t_theta = self._follow(self.m_theta, theta0)
        self.t_gamma = self.t_theta - self.t_alpha
        self.t_nz = self._follow(self.m_nz, -1.0) - k * 4.0 * self.alpha_g
        self.t_vdot = self._follow(self.m_vdot, 0.0)
        self.t_beta = self._follow(self.m_beta, 0.0) + k * self.beta_g
        self.t_r = self._follow(self.m_r, 0.0)
        self.t_p = self._follow(self.m_p, 0.0)
        self.t_phi = self._follow(self.m_phi, 0.0)
        self.t_ny = self._follow(self.m_ny, 0.0) - k * 1.5 * self.beta_g
        self.noise = rng.standard_normal((4, self.n)) * 1e-4

    def _follow(self, model: np.ndarray, trim: float) -> np.ndarray:
        delayed = np.interp(self.t - TIFS_DELAY, self.t, model, left=model[0])
        return trim + TIFS_GAIN * (delayed - trim)

    def state(self, k: int, which: str):
        m = which != "tifs"
        s = signals.AircraftState(
            stamp=k * DT,
            frame=k,
            reference={"model": 0, "model_tcg": 1, "tifs": 2}[which],
            airspeed=V_TRUE,
            altitude=3048.0,
            equivalent_airspeed=V_TRUE / 1.16,
            mach=V_TRUE / 328.4,
            alpha=(self.m_alpha if m else self.t_alpha)[k],
            alpha_dot=(self.m_alpha_dot if m else np.gradient(self.t_alpha, DT))[k],
            q=(self.m_q if m else self.t_q)[k],
            q_dot=(np.gradient(self.m_q, DT) if m else np.gradient(self.t_q, DT))[k],
            theta=(self.m_theta if m else self.t_theta)[k],
            gamma=(self.m_gamma if m else self.t_gamma)[k],
            n_z=(self.m_nz if m else self.t_nz)[k],
            n_z_pilot=(self.m_nz if m else self.t_nz)[k],
            airspeed_dot=(self.m_vdot if m else self.t_vdot)[k],
            beta=(self.m_beta if m else self.t_beta)[k],
            r=(self.m_r if m else self.t_r)[k],
            p=(self.m_p if m else self.t_p)[k],
            phi=(self.m_phi if m else self.t_phi)[k],
            psi=0.0,
            n_y=(self.m_ny if m else self.t_ny)[k],
            n_y_pilot=(self.m_ny if m else self.t_ny)[k],
        )
        return s

    def records(self, k: int) -> dict[str, object]:
        """Every record of frame k, by patch-panel prefix."""
        t = k * DT
        model_tcg = self.state(k, "model_tcg")
        tifs = self.state(k, "tifs")
        err = signals.FollowingErrors(stamp=t, frame=k)
        for name in ("alpha", "theta", "q", "beta", "phi", "p", "r"):
            setattr(err, f"e_{name}", getattr(model_tcg, name) - getattr(tifs, name))
        err.e_n_z = model_tcg.n_z - tifs.n_z
        err.e_n_y = model_tcg.n_y - tifs.n_y
        servo = signals.ServoStates(stamp=t, frame=k, vss_engaged=True, heartbeat_fresh=True)
        servo.elevator.position = self.elevator[k] - 0.5 * (tifs.alpha - model_tcg.alpha)
        servo.elevator.command = servo.elevator.position
        servo.rudder.position = self.rudder[k]
        servo.direct_lift_flap.position = -3.0 * self.alpha_g[k]
        servo.direct_lift_flap.rate = -3.0 * np.gradient(self.alpha_g, DT)[k]
        servo.side_force_surface.rate = -2.0 * np.gradient(self.beta_g, DT)[k]
        return {
            "tifs": tifs,
            "model_tcg": model_tcg,
            "model": self.state(k, "model"),
            "err": err,
            "servo": servo,
            "gust": signals.GustEstimate(
                stamp=t, frame=k, source=1, alpha_g=self.alpha_g[k], beta_g=self.beta_g[k], airspeed_g=0.0
            ),
            "air": signals.AirData(
                stamp=t,
                frame=k,
                alpha_vane=tifs.alpha + self.noise[0, k],
                beta_vane=tifs.beta + self.noise[1, k],
                true_airspeed=V_TRUE,
            ),
            "auto": signals.ModelControls(
                stamp=t,
                frame=k,
                elevator=self.elevator[k],
                aileron=0.0,
                rudder=self.rudder[k],
                source="auto_input:step",
            ),
            "model_ctl": signals.ModelControls(
                stamp=t, frame=k, elevator=self.elevator[k], aileron=0.0, rudder=self.rudder[k], source="feel_system"
            ),
            "vss": signals.VssStatus(stamp=t, frame=k, state=1, engage_light=True),
        }


def write_bag(path, flight: SyntheticFlight, prefixes=None, custom=None, **writer_kw):
    """Write the synthetic flight to a bag with the batch simulator's producer (records -> CDR)."""
    from tifs_vss.io.bag import BagWriter

    with BagWriter(path, custom_data=custom, **writer_kw) as w:
        for k in range(flight.n):
            recs = flight.records(k)
            for prefix in prefixes or recs:
                w.write_record(prefix, recs[prefix])
    return path
