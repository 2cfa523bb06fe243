"""The turbulence blocks: continuous turbulence streamed at the frame rate from a seed, discrete gusts, and the
canned or natural gust source of a run (report Sections 2.5, 4.4.4 and 6.1 to 6.4).

The random process itself (intensities, forming filters, spectra): :mod:`..physics.turbulence_model`. The
generator broadcasts over an ensemble. Design notes (streaming generation): docs/turbulence_and_gust_estimation.md.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ..contract import signals
from ..contract.config import ConfigError, Section, load_yaml, resolve
from ..contract.values import scalar_or_array
from ..physics.turbulence_model import (
    COMPONENTS,
    MIN_AIRSPEED,
    MODELS,
    SEVERITIES,
    GustSample,
    IntensityModel,
    MilF8785C,
    TurbulenceSpec,
    discretize,
    gust_record,
    gust_system,
    sqrtm_psd,
    stationary_covariance,
)
from . import streams

# Random-stream ids of the blocks in this module, for numpy.random.default_rng([scenario_seed, block_id]).
BLOCK_ID_NATURAL_TURBULENCE = 41
BLOCK_ID_CANNED_TURBULENCE = 42


class TurbulenceGenerator:
    """Continuous turbulence at the frame rate, reproducible from a seed, vectorized over an ensemble.

    ``intensity`` is a :class:`TurbulenceSpec` (fixed) or a :class:`MilF8785C` (from altitude). Order of
    effects in :meth:`step`: (1) intensities and scale lengths at the altitude; (2) the filters are retuned
    (rediscretized) when airspeed, intensity or scale length has moved by more than ``retune_rtol`` since the
    last tuning, or dt changed (the state is kept, and the outputs are states, so they stay continuous); (3)
    x_{k+1} = Phi x_k + S n_k with ``4 + ...`` fresh standard normals per member; (4) outputs y = C x.
    The first :meth:`step` after :meth:`reset` returns the initial state, drawn from the stationary
    distribution at that step's condition (``start="stationary"``) or zero (``start="zero"``).
    Members whose airspeed is not finite or below 1 m/s get NaN outputs and keep their state.
    """

    def __init__(
        self,
        intensity: IntensityModel,
        *,
        seed: Any = 0,
        rng: np.random.Generator | None = None,
        ensemble: int | None = None,
        start: str = "stationary",
        retune_rtol: float = 0.005,
    ):
        if start not in ("stationary", "zero"):
            raise ValueError(f"start {start!r}: expected 'stationary' or 'zero'")
        self.intensity = intensity
        self._seed = seed
        self._rng_given = rng
        self.shape: tuple = () if ensemble is None else (int(ensemble),)
        self.start = start
        self.retune_rtol = float(retune_rtol)
        self.reset()

    def reset(self, seed: Any = None) -> None:
        """Restart the random stream (from ``seed`` if given) and draw a fresh initial state at the next step."""
        if seed is not None:
            self._seed, self._rng_given = seed, None
        self.rng = self._rng_given if self._rng_given is not None else streams.generator(self._seed)
        self._x: np.ndarray | None = None
        self._tuned: tuple | None = None
        self._Phi = self._S = self._C = None
        self.retunes = 0

    def _tune(self, spec: TurbulenceSpec, V: np.ndarray, dt: float) -> None:
        """The discrete filters at airspeed V and the spec's intensities, retuned when one of them moved by
        more than ``retune_rtol``. In an ensemble each member is retuned on its own moves alone, so a member's
        turbulence is that of its single run whatever the other members fly (a tripped member slowing down
        must not retune the others)."""
        if self._tuned is not None and self._tuned[0] == dt:
            if spec is self._tuned[1] and np.array_equal(V, self._tuned[2]):
                return  # the common case: nothing moved
            new = (V, *spec.params())
            moved = self._moved(new, self._tuned[3:])
            if not np.any(moved):
                return
            if self._Phi.ndim > 2 and np.ndim(moved) > 0 and not np.all(moved):
                self._retune_members(spec, V, dt, moved)
                return
        key = (dt, spec, V.copy(), V.copy(), *(np.array(p, dtype=float) for p in spec.params()))
        sys = gust_system(spec, V)
        self._sys = sys
        self._Phi, Q = discretize(sys.A, sys.B, dt)
        self._S = sqrtm_psd(Q)
        self._C = sys.C
        self._tuned = key
        self.retunes += 1

    def _moved(self, new: tuple, old: tuple) -> Any:
        """Per member (or for the whole run): a value moved beyond ``retune_rtol`` since it was tuned."""
        moved = np.zeros(self.shape, dtype=bool)
        for a, b in zip(new, old, strict=True):
            d = np.abs(np.asarray(a, dtype=float) - b) > self.retune_rtol * np.abs(b)
            moved = moved | np.broadcast_to(d, np.broadcast_shapes(d.shape, self.shape))
        return moved

    def _retune_members(self, spec: TurbulenceSpec, V: np.ndarray, dt: float, moved: np.ndarray) -> None:
        """Retune only the ``moved`` members (their filters at their own V and intensities)."""
        sel = np.broadcast_to(moved, self.shape)
        fields = ("sigma_u", "sigma_v", "sigma_w", "L_u", "L_v", "L_w", "wingspan")
        part = {f: np.broadcast_to(np.asarray(getattr(spec, f), dtype=float), self.shape)[sel] for f in fields}
        sub = gust_system(replace(spec, **part), np.broadcast_to(V, self.shape)[sel])
        Phi, Q = discretize(sub.A, sub.B, dt)
        self._Phi, self._S = self._Phi.copy(), self._S.copy()
        self._Phi[sel], self._S[sel] = Phi, sqrtm_psd(Q)
        tuned_V = np.where(sel, V, self._tuned[3])
        params = tuple(
            np.where(sel, np.asarray(p, dtype=float), old)
            for p, old in zip(spec.params(), self._tuned[4:], strict=True)
        )
        self._tuned = (dt, spec, V.copy(), tuned_V, *params)
        self.retunes += 1

    def step(self, dt: float, airspeed: Any, altitude: Any = None) -> GustSample:
        """Turbulence at this frame for true airspeed [m/s] and pressure altitude [m], then advance by dt [s]."""
        if not (dt > 0.0 and math.isfinite(dt)):
            raise ValueError(f"dt = {dt!r}: expected a finite time step > 0 s")
        V = np.asarray(airspeed, dtype=float)
        if np.broadcast_shapes(V.shape, self.shape) != self.shape:
            raise ValueError(f"airspeed of shape {V.shape} does not fit an ensemble of shape {self.shape}")
        valid = np.isfinite(V) & (V >= MIN_AIRSPEED)
        V_safe = np.where(valid, V, 100.0)  # the filters of a bad member are tuned anywhere; its output is NaN
        valid = np.broadcast_to(valid, self.shape)
        spec = self.intensity.spec(altitude)
        self._tune(spec, V_safe, float(dt))
        ns = self._C.shape[1]
        if self._x is None:
            if self.start == "stationary":
                L = sqrtm_psd(stationary_covariance(self._sys.A, self._sys.B))
                self._x = np.einsum("...ij,...j->...i", L, self.rng.standard_normal((*self.shape, ns)))
            else:
                self._x = np.zeros((*self.shape, ns))
        y = self._x @ self._C.T
        noise = self.rng.standard_normal((*self.shape, ns))
        if self._Phi.ndim == 2:  # one condition for the whole ensemble
            x_next = self._x @ self._Phi.T + noise @ self._S.T
        else:
            x_next = np.einsum("...ij,...j->...i", self._Phi, self._x) + np.einsum("...ij,...j->...i", self._S, noise)
        self._x = np.where(valid[..., None], x_next, self._x)
        return GustSample.from_array(np.where(valid[..., None], y, np.nan))


# -- discrete gusts (1 - cosine) ---------------------------------------------------------------------------


@dataclass(frozen=True)
class DiscreteGust:
    """A 1 - cosine discrete gust (MIL-F-8785C 3.7.3): air-mass velocity along one body axis.

    The gust rises as (v_m/2)(1 - cos(pi x/d_m)) over the gradient distance ``length`` d_m [m], holds v_m for
    ``hold`` [m] (0: the full 1 - cosine gust of length 2 d_m; inf: a ramp that stays), and falls back the
    same way; x is the distance flown [m] since ``start`` [s]. ``amplitude`` v_m [m/s]. Its rate gusts follow
    from the frozen field: q_g = dw_g/dx, r_g = -dv_g/dx (no spanwise averaging: a discrete gust is a front
    across the whole span).
    """

    component: str
    amplitude: float
    length: float
    start: float = 0.0
    hold: float = 0.0

    def __post_init__(self):
        if self.component not in ("u", "v", "w"):
            raise ValueError(f"discrete gust component {self.component!r}: expected one of ['u', 'v', 'w']")
        if not (self.length > 0.0 and math.isfinite(self.length)):
            raise ValueError(f"discrete gust length {self.length!r}: expected a finite value > 0 m")
        if not (self.hold >= 0.0) or not math.isfinite(self.amplitude):
            raise ValueError("discrete gust hold must be >= 0 m and the amplitude finite")

    def profile(self, x: Any) -> tuple[Any, Any]:
        """Velocity [m/s] and its distance gradient [1/s] at distance ``x`` [m] into the gust."""
        x = np.asarray(x, dtype=float)
        d, vm, hold = self.length, self.amplitude, self.hold
        k = math.pi / d
        rising = (x >= 0.0) & (x < d)
        held = (x >= d) & (x <= d + hold)
        xf = np.where(math.isinf(hold), -1.0, x - d - hold)  # distance into the fall (never, for a ramp)
        falling = (xf > 0.0) & (xf < d)
        v = np.where(rising, 0.5 * vm * (1.0 - np.cos(k * x)), 0.0)
        v = np.where(held, vm, v)
        v = np.where(falling, 0.5 * vm * (1.0 + np.cos(k * xf)), v)
        g = np.where(rising, 0.5 * vm * k * np.sin(k * x), 0.0)
        g = np.where(falling, -0.5 * vm * k * np.sin(k * xf), g)
        return scalar_or_array(v), scalar_or_array(g)


# -- the output filter of Sections 6.3 and 6.4 -------------------------------------------------------------


class FirstOrderLag:
    """First-order filter y/x = 1/(tau s + 1) with corner 1/(2 pi tau) [Hz] (Sections 6.3, 6.4).

    Discretized exactly for an input that is linear between samples (first-order hold):
    y_k = a y_{k-1} + (1 - a) x_{k-1} + (x_k - x_{k-1}) (1 - tau (1 - a)/dt), a = exp(-dt/tau); no added delay.
    The first step after :meth:`reset` starts in steady state at its input (or at the reset value).
    Broadcasts over arrays. ``tau`` may be changed per step (the estimator's speed-dependent lags).
    """

    def __init__(self, *, corner_hz: float | None = None, tau: float | None = None):
        if (corner_hz is None) == (tau is None):
            raise ValueError("give exactly one of corner_hz or tau")
        tau = 1.0 / (2.0 * math.pi * corner_hz) if corner_hz is not None else tau
        if not (tau > 0.0 and math.isfinite(tau)):
            raise ValueError(f"time constant {tau!r}: expected a finite value > 0 s")
        self.tau = float(tau)
        self.reset()

    @property
    def corner_hz(self) -> float:
        return 1.0 / (2.0 * math.pi * self.tau)

    def reset(self, value: Any = None) -> None:
        self._x = self._y = None if value is None else np.asarray(value, dtype=float)

    def step(self, dt: float, x: Any, tau: Any = None) -> Any:
        """Output at this sample for input ``x``; a non-finite input (or tau) gives NaN there and leaves the
        filter's state as it was, so one bad frame does not poison the filter."""
        x = np.asarray(x, dtype=float)
        if self._y is None:
            self._x = self._y = x.copy()
            return scalar_or_array(x)
        tau = self.tau if tau is None else np.asarray(tau, dtype=float)
        with np.errstate(invalid="ignore", over="ignore"):
            a = np.exp(-dt / tau)
            b0 = 1.0 - tau * (1.0 - a) / dt
            y = a * self._y + (1.0 - a) * self._x + (x - self._x) * b0
        y = np.where(np.isfinite(self._y), y, x)  # an element never yet valid starts at its input
        good = np.isfinite(x) & np.isfinite(tau)
        self._y = np.where(good, y, self._y)
        self._x = np.where(good, x, self._x)
        return scalar_or_array(np.where(good, y, np.nan))


# -- the configured block: canned or natural turbulence ----------------------------------------------------


@dataclass(frozen=True)
class TurbulenceSettings:
    """One turbulence source as configured (config/turbulence.yaml, section ``canned`` or ``natural``)."""

    enabled: bool
    model: str  # dryden | von_karman | none (discrete gusts only)
    intensity: Any  # TurbulenceSpec or MilF8785C, or None when model == "none"
    components: tuple[str, ...] = COMPONENTS
    output_filter_hz: float | None = None
    discrete_gusts: tuple[DiscreteGust, ...] = ()


def _merge(base: Any, override: Any) -> Any:
    if isinstance(base, dict) and isinstance(override, dict):
        out = dict(base)
        for k, v in override.items():
            out[k] = _merge(base.get(k), v) if k in base else v
        return out
    return override


SOURCES = ("canned", "natural")  # the sources of config/turbulence.yaml: the taped gusts and the natural air


def load_settings(
    path: str = "turbulence.yaml", section: str = "canned", overrides: dict | None = None
) -> TurbulenceSettings:
    """Read one source's settings (``canned`` or ``natural``), with ``overrides`` (a mapping in the file's
    layout, e.g. a scenario's ``gust.turbulence``) merged over the file. A bad value raises ConfigError
    naming file, key, value and range."""
    file = resolve(path)
    data = load_yaml(file)
    if overrides:
        if not isinstance(overrides, dict):
            raise ConfigError(file, "<overrides>", overrides, "a mapping of turbulence settings")
        data = _merge(data, overrides)
    top = Section(data, file)
    ground = top.section("aircraft").si("ground_elevation", "length")
    names = [n for n in top.keys() if n != "aircraft"]
    strays = [n for n in names if n not in SOURCES]
    if strays:  # a misspelt source would otherwise be skipped as "the other source", never read
        raise top.error(strays[0], data[strays[0]], f"no such key (known here: {['aircraft', *SOURCES]})")
    if section not in names:
        raise ConfigError(top.file, section, "<missing>", f"one of the sections {names}")
    for other in names:
        if other != section:
            top.skip(other)
    s = top.section(section)
    enabled = s.flag("enabled")
    wingspan = s.si("wingspan", "length", bounds=(1.0, 200.0), bounds_unit="m")
    model = s.choice("model", (*MODELS, "none"))
    intensity = None
    if model != "none":
        kind = s.choice("intensity", (*SEVERITIES, "given"))
        if kind == "given":
            sigma = s.si("sigma", "speed", bounds=(0.0, None))
            scale = s.si("scale_length", "length", bounds=(1.0, None), bounds_unit="m")
            intensity = TurbulenceSpec.isotropic(sigma, scale, wingspan, model)
        else:
            s.skip("sigma", "scale_length")
            intensity = MilF8785C(kind, model, wingspan, ground)
    else:
        s.skip("intensity", "sigma", "scale_length")
    components = s.raw("components", default=list(COMPONENTS))
    if isinstance(components, dict):
        components = components.get("value")
    if not isinstance(components, list) or not set(components) <= set(COMPONENTS):
        raise s.error("components", components, f"a list of components from {list(COMPONENTS)}")
    filt = s.section("output_filter")
    corner = filt.si("corner", "frequency", bounds=(0.01, 1000.0), bounds_unit="Hz")
    corner = corner if filt.flag("enabled") else None
    gusts = []
    raw = s.raw("discrete_gusts", default=[])
    if not isinstance(raw, list):
        raise s.error("discrete_gusts", raw, "a list of gusts")
    for i, item in enumerate(raw):
        g = Section(item, top.file, s.key(f"discrete_gusts[{i}]"))
        gusts.append(
            DiscreteGust(
                component=g.choice("component", ("u", "v", "w")),
                amplitude=g.si("amplitude", "speed"),
                length=g.si("length", "length", bounds=(0.1, None), bounds_unit="m"),
                start=g.si("start", "time", bounds=(0.0, None)),
                hold=g.si("hold", "length", required=False, default=0.0, default_unit="m", bounds=(0.0, None)),
            )
        )
        g.finish()
    top.finish()
    return TurbulenceSettings(enabled, model, intensity, tuple(components), corner, tuple(gusts))


class TurbulenceSource:
    """Canned turbulence for the model (the report's taped gust, Section 2.5) or the natural atmosphere the
    airframe flies through: continuous turbulence plus discrete gusts, an optional first-order output filter
    (1.6 Hz with the MIL spectra, Section 6.4), as GustEstimate records.

    Order of effects in :meth:`step`: (1) continuous turbulence (:class:`TurbulenceGenerator`); (2) plus the
    discrete gusts at the distance flown since each one's start; (3) components not configured are zeroed;
    (4) output filter on the six components; (5) alpha_g, beta_g, airspeed_g from the airspeed (and the
    inertial velocity, if given). Disabled: zero gust, source NONE (smooth air). Time is counted from reset.
    """

    def __init__(self, settings: TurbulenceSettings, *, seed: Any = 0, ensemble: int | None = None):
        self.settings = settings
        self.shape: tuple = () if ensemble is None else (int(ensemble),)
        self.generator = (
            TurbulenceGenerator(settings.intensity, seed=seed, ensemble=ensemble) if settings.model != "none" else None
        )
        self.filter = FirstOrderLag(corner_hz=settings.output_filter_hz) if settings.output_filter_hz else None
        self._mask = np.array([c in settings.components for c in COMPONENTS], dtype=float)
        self.reset()

    @classmethod
    def from_config(
        cls,
        section: str = "canned",
        path: str = "turbulence.yaml",
        *,
        overrides: dict | None = None,
        seed: Any = 0,
        ensemble: int | None = None,
    ) -> TurbulenceSource:
        """The configured source; ``seed`` as for numpy.random.default_rng (e.g. [scenario_seed, block_id])."""
        return cls(load_settings(path, section, overrides), seed=seed, ensemble=ensemble)

    def reset(self, seed: Any = None) -> None:
        if self.generator is not None:
            self.generator.reset(seed)
        if self.filter is not None:
            self.filter.reset()
        self.time = 0.0
        self._distance = [np.zeros(self.shape) for _ in self.settings.discrete_gusts]

    def sample(self, dt: float, airspeed: Any, altitude: Any = None) -> GustSample:
        """Steps (1) to (4): the gust field at the c.g. this frame, then advance by ``dt`` [s]."""
        if self.generator is not None:
            y = self.generator.step(dt, airspeed, altitude).as_array()
        else:
            y = np.zeros((*self.shape, 6))
        V = np.broadcast_to(np.asarray(airspeed, dtype=float), self.shape)
        for i, gust in enumerate(self.settings.discrete_gusts):
            v, grad = gust.profile(self._distance[i])
            j = COMPONENTS.index(gust.component)
            y[..., j] += v
            if gust.component == "w":
                y[..., COMPONENTS.index("q")] += grad
            elif gust.component == "v":
                y[..., COMPONENTS.index("r")] -= grad
            if self.time + 0.5 * dt >= gust.start:
                self._distance[i] = self._distance[i] + V * dt
        self.time += dt
        y = y * self._mask
        if self.filter is not None:
            y = self.filter.step(dt, y)
        return GustSample.from_array(np.asarray(y))

    def step(
        self,
        dt: float,
        airspeed: Any,
        altitude: Any = None,
        *,
        inertial_velocity: Sequence[Any] | None = None,
        frame: int = 0,
        stamp: float = math.nan,
    ) -> Any:
        """The GustEstimate record of this frame (source CANNED, or NONE when disabled)."""
        if not self.settings.enabled:
            self.time += dt
            return zero_gust_record(self.shape, frame=frame, stamp=stamp)
        sample = self.sample(dt, airspeed, altitude)
        return gust_record(sample, airspeed, inertial_velocity=inertial_velocity, frame=frame, stamp=stamp)


def zero_gust_record(shape: tuple = (), *, frame: int = 0, stamp: float = math.nan) -> Any:
    """Smooth air: a GustEstimate with every component zero and source NONE."""
    zero = scalar_or_array(np.zeros(shape))
    fields = ("alpha_g", "beta_g", "airspeed_g", *(f"{c}_g" for c in COMPONENTS))
    return signals.GustEstimate(
        stamp=stamp, frame=frame, source=signals.GustEstimate.SOURCE_NONE, **dict.fromkeys(fields, zero)
    )
