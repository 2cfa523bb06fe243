"""Flight-data-recorder mode, after the TIFS data system (report Section VIII: "up to 58 channels ... 50 or 100
samples of each channel per second ... a 10-bit binary number plus a sign bit").

Per frame: an anti-aliasing Butterworth whose cutoff follows the record speed, sampling every
``frame_rate / sample_rate`` frames, and optional 10-bit-plus-sign quantization of each channel's full scale.
The channels are patch-panel signals (``config/fdr.yaml``), written as ``tifs_msgs/SignalSample`` on
:data:`FDR_TOPIC`; values broadcast as ``(..., n_channels)``. Design notes: docs/data.md.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
from scipy import signal as sps

from ..contract import units
from ..contract.config import ConfigError, Section
from ..contract.patch_panel import PatchPanel
from ..contract.patch_panel import default as default_panel

FDR_TOPIC = "/fdr/channels"  # the channel table in a bag (tifs_msgs/SignalSample)
MAX_CHANNELS = 58  # Section VIII
SAMPLE_RATES = (50.0, 100.0)  # [samples/s], Section VIII
WORD_BITS = 10  # magnitude bits; plus a sign bit (Section VIII)
FULL_SCALE_WORD = 2**WORD_BITS - 1  # 1023


@dataclass(frozen=True)
class FdrChannel:
    """One recorded channel: a patch-panel signal and its full scale [SI unit of the signal]."""

    name: str
    unit: str
    full_scale: float
    description: str = ""


@dataclass(frozen=True)
class FdrConfig:
    """The recorder set-up of ``config/fdr.yaml``."""

    channels: tuple[FdrChannel, ...]
    sample_rate: float  # [samples/s]: 50 or 100
    cutoff_ratio: float  # anti-aliasing cutoff / sample rate [1]
    filter_order: int
    quantize: bool

    @property
    def names(self) -> list[str]:
        return [c.name for c in self.channels]

    @property
    def full_scales(self) -> np.ndarray:
        return np.array([c.full_scale for c in self.channels])

    @property
    def cutoff(self) -> float:
        """Anti-aliasing cutoff [Hz]; follows the sample rate."""
        return self.cutoff_ratio * self.sample_rate


def load_config(path: str = "fdr.yaml", panel: PatchPanel | None = None) -> FdrConfig:
    """Load and check ``config/fdr.yaml``: every channel a patch-panel signal, full scale in its unit."""
    panel = panel or default_panel()
    sec = Section.open(path)
    rate = sec.si("sample_rate", "frequency")
    if not any(math.isclose(rate, r) for r in SAMPLE_RATES):
        raise sec.error("sample_rate", rate, "50 or 100 samples/s (Section VIII)")
    aa = sec.section("anti_alias")
    ratio = aa.number("cutoff_ratio", bounds=(0.01, 0.5))
    order = aa.integer("order", bounds=(1, 8))
    quantize_on = sec.flag("quantize")
    raw = sec.raw("channels")
    if not isinstance(raw, list) or not raw:
        raise sec.error("channels", raw, "a list of {signal: ..., full_scale: {...}}")
    if len(raw) > MAX_CHANNELS:
        raise sec.error("channels", f"{len(raw)} channels", f"at most {MAX_CHANNELS} (Section VIII)")
    channels, seen = [], set()
    for i, item in enumerate(raw):
        ch = Section(item, sec.file, f"channels[{i}]")
        name = ch.text("signal")
        if name not in panel.signals:
            raise ch.error("signal", name, "a patch-panel signal name (tifs patch-panel lists them)")
        if name in seen:
            raise ch.error("signal", name, "each signal once")
        seen.add(name)
        unit = panel.signals[name].unit
        try:
            dimension = units.dimension(unit)
        except KeyError:
            raise ch.error("signal", name, f"a signal with a known unit (its unit is {unit!r})") from None
        q = ch.quantity("full_scale", dimension)
        if not q.value > 0:
            raise ch.error("full_scale", q.raw, "a positive full scale")
        ch.finish()
        channels.append(FdrChannel(name, unit, q.value, q.description))
    sec.finish()
    return FdrConfig(tuple(channels), rate, ratio, order, quantize_on)


def quantize(x, full_scale, bits: int = WORD_BITS) -> tuple[np.ndarray, np.ndarray]:
    """``(value, saturated)``: ``x`` as a ``bits``-bit magnitude plus sign of ``full_scale``
    (Section VIII: 10 bits plus sign). NaN stays NaN and is not saturated."""
    x = np.asarray(x, dtype=float)
    fs = np.asarray(full_scale, dtype=float)
    levels = 2**bits - 1
    lsb = fs / levels
    with np.errstate(invalid="ignore"):
        words = np.clip(np.rint(x / lsb), -levels, levels)
        saturated = np.abs(x) > fs
    return words * lsb, saturated


def words(x, full_scale, bits: int = WORD_BITS) -> np.ndarray:
    """The recorded integer words, ``-1023 ... 1023`` for 10 bits (sign and magnitude); NaN gives 0."""
    x = np.asarray(x, dtype=float)
    levels = 2**bits - 1
    w = np.clip(np.rint(np.nan_to_num(x) / (np.asarray(full_scale, dtype=float) / levels)), -levels, levels)
    return w.astype(np.int16)


class AntiAliasFilter:
    """Butterworth low-pass of ``order`` at ``cutoff`` [Hz], discretized at ``frame_rate`` [Hz] by the
    bilinear transform with the cutoff prewarped (scipy.signal.butter), as second-order sections in
    transposed direct form II. State per channel, broadcast over ``shape`` (e.g. ``(ensemble, n)``).

    Its magnitude is the digital Butterworth's, ``1 / sqrt(1 + (tan(pi f/fs) / tan(pi fc/fs))^(2 order))``.
    """

    def __init__(self, cutoff: float, frame_rate: float, order: int = 2, shape: tuple[int, ...] = (1,)):
        if not 0 < cutoff < 0.5 * frame_rate:
            raise ValueError(f"anti-alias cutoff {cutoff} Hz must lie below the frame Nyquist {0.5 * frame_rate} Hz")
        self.cutoff, self.frame_rate, self.order = float(cutoff), float(frame_rate), int(order)
        self.sos = sps.butter(self.order, self.cutoff, btype="low", fs=self.frame_rate, output="sos")
        self._zi = sps.sosfilt_zi(self.sos)  # (sections, 2) steady state for a unit input
        self.shape = tuple(shape)
        self.z = np.zeros((len(self.sos), 2, *self.shape))
        self._fresh = np.ones(self.shape, dtype=bool)  # channel restarts at its next finite input

    def reset(self, x0=None) -> None:
        """Restart every channel; with ``x0``, in steady state at ``x0`` (no start-up transient)."""
        self._fresh[...] = True
        self.z[...] = 0.0
        if x0 is not None:
            x0 = np.broadcast_to(np.asarray(x0, dtype=float), self.shape)
            ok = np.isfinite(x0)
            self.z[...] = np.where(ok, self._zi.reshape(self._zi.shape + (1,) * len(self.shape)) * x0, 0.0)
            self._fresh = ~ok

    def step(self, x) -> np.ndarray:
        """Filter one frame of inputs; returns the outputs (NaN where the input is not finite)."""
        x = np.broadcast_to(np.asarray(x, dtype=float), self.shape)
        finite = np.isfinite(x)
        start = self._fresh & finite
        if start.any():
            zi = self._zi.reshape(self._zi.shape + (1,) * len(self.shape)) * np.where(start, x, 0.0)
            self.z = np.where(start, zi, self.z)
        xs = np.where(finite, x, 0.0)
        y = xs
        for i, (b0, b1, b2, _a0, a1, a2) in enumerate(self.sos):
            z0, z1 = self.z[i, 0], self.z[i, 1]
            out = b0 * y + z0
            self.z[i, 0] = np.where(finite, b1 * y - a1 * out + z1, z0)
            self.z[i, 1] = np.where(finite, b2 * y - a2 * out, z1)
            y = out
        self._fresh = np.where(finite, False, True)
        return np.where(finite, y, np.nan)

    def magnitude(self, f) -> np.ndarray:
        """|H| at frequencies ``f`` [Hz] (for plots and checks)."""
        _, h = sps.sosfreqz(self.sos, worN=np.atleast_1d(np.asarray(f, dtype=float)), fs=self.frame_rate)
        return np.abs(h)


@dataclass
class FdrSample:
    """One recorded sample of every channel."""

    frame: int
    values: np.ndarray  # [SI unit of each channel], shape (..., n_channels)
    saturated: np.ndarray  # bool, same shape


class FlightDataRecorder:
    """The flight-data-recorder block: filter every frame, sample at the record rate, quantize.

    ``frame_rate`` [Hz] is the VSS frame rate (100 Hz by default); it must be an integer multiple of the
    sample rate. Order of effects per :meth:`step`: filter, decimate, quantize. Saturation counts per
    channel accumulate in ``saturation_counts``.
    """

    def __init__(self, config: FdrConfig, frame_rate: float = 100.0, ensemble_shape: tuple[int, ...] = ()):
        ratio = frame_rate / config.sample_rate
        if ratio < 1 - 1e-9 or abs(ratio - round(ratio)) > 1e-9:
            raise ConfigError(
                "fdr.yaml", "sample_rate", config.sample_rate, f"a divisor of the frame rate {frame_rate:g} Hz"
            )
        self.config = config
        self.frame_rate = float(frame_rate)
        self.decimation = int(round(ratio))
        self.shape = (*ensemble_shape, len(config.channels))
        self.full_scale = config.full_scales
        self.filter = AntiAliasFilter(config.cutoff, frame_rate, config.filter_order, self.shape)
        self.saturation_counts = np.zeros(self.shape, dtype=np.int64)
        self.samples = 0

    def reset(self, values=None) -> None:
        """Restart; with ``values`` the filters start in steady state there."""
        self.filter.reset(values)
        self.saturation_counts[...] = 0
        self.samples = 0

    def step(self, frame: int, values) -> FdrSample | None:
        """One frame of channel values (``(..., n_channels)``, SI). Returns the sample when one is due."""
        y = self.filter.step(values)
        if int(frame) % self.decimation:
            return None
        if self.config.quantize:
            y, saturated = quantize(y, self.full_scale)
        else:
            with np.errstate(invalid="ignore"):
                saturated = np.abs(y) > self.full_scale
        self.saturation_counts += saturated
        self.samples += 1
        return FdrSample(int(frame), y, saturated)


class FrameAssembler:
    """Collects channel values of one frame from several sources that arrive in any order.

    Frame k is released, in frame order, when every source has delivered frame k, or when some source is
    more than ``max_lag`` frames ahead of it (a source late or lost: its last values are held, and the
    frame is counted in ``incomplete``). Released values are full channel vectors in ``names`` order
    (NaN until a channel's first value).
    """

    def __init__(self, names: Iterable[str], sources: dict[str, list[str]], max_lag: int = 5):
        self.names = list(names)
        self.index = {n: i for i, n in enumerate(self.names)}
        self.sources = {s: list(chs) for s, chs in sources.items()}
        self.max_lag = int(max_lag)
        self.latest = np.full(len(self.names), np.nan)
        self.pending: dict[int, dict[str, dict[str, float]]] = {}
        self.head = -1
        self.released = -1
        self.incomplete = 0
        self.stale = 0  # messages older than the last released frame

    def add(self, source: str, frame: int, values: dict[str, float]) -> list[tuple[int, np.ndarray]]:
        """Add one source's values of ``frame``; returns the frames now complete, in order."""
        frame = int(frame)
        if frame <= self.released:
            self.stale += 1
            return []
        self.pending.setdefault(frame, {})[source] = values
        self.head = max(self.head, frame)
        return self._release()

    def flush(self) -> list[tuple[int, np.ndarray]]:
        """Release everything pending (end of the record)."""
        out = []
        for frame in sorted(self.pending):
            out.append(self._emit(frame))
        return out

    def _release(self) -> list[tuple[int, np.ndarray]]:
        out = []
        for frame in sorted(self.pending):
            if len(self.pending[frame]) == len(self.sources) or self.head - frame > self.max_lag:
                out.append(self._emit(frame))
            else:
                break
        return out

    def _emit(self, frame: int) -> tuple[int, np.ndarray]:
        got = self.pending.pop(frame)
        if len(got) < len(self.sources):
            self.incomplete += 1
        for values in got.values():
            for name, v in values.items():
                self.latest[self.index[name]] = v
        self.released = frame
        return frame, self.latest.copy()
