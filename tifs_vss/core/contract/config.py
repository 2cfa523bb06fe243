"""Loading and validating the project's YAML configuration: one source of truth, checked once.

Every physical value in ``config/*.yaml`` is written with its unit, its range and its origin::

    travel_min: {value: -26.0, unit: deg, min: -40.0, max: 0.0, source: "Table 4.1",
                 description: "elevator travel, trailing edge up"}

The code reads what it needs through :class:`Section`, stating the dimension it expects (and, where the
physics demands, hard bounds). Values are returned in SI. When the section is finished, any key that was
not read is an error, so a misspelt key never passes silently. Every problem raises :class:`ConfigError`,
whose message names the file, the key, the value and what was expected, on one line.
"""

from __future__ import annotations

import functools
import math
import os
import sys
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from . import units

_QUANTITY_KEYS = {"value", "unit", "min", "max", "source", "description"}


class ConfigError(Exception):
    """A configuration problem, with file, key, value and what was expected."""

    exit_status = 2

    def __init__(self, file: str | os.PathLike | None, key: str, value: Any, expected: str):
        self.file = str(file) if file is not None else "<config>"
        self.key = key
        self.value = value
        self.expected = expected
        super().__init__(str(self))

    def __str__(self) -> str:
        key = self.key or "<top level>"
        return f"{self.file}: {key}: got {self.value!r}, expected {self.expected}"


@dataclass(frozen=True)
class Quantity:
    """A documented config value. ``value``, ``min`` and ``max`` are SI; ``raw`` is as written."""

    value: float
    unit: str
    raw: float
    min: float | None
    max: float | None
    source: str
    description: str
    key: str


def repo_root() -> Path:
    """The checkout this package was imported from (where ``config/`` lives in development)."""
    return Path(__file__).resolve().parents[3]


def installed_share(*parts: str) -> Path | None:
    """An installed ``share/<parts>`` directory: under a prefix of ``$AMENT_PREFIX_PATH`` (a ROS 2 workspace),
    else under this interpreter's prefix (``pip install .``); None if neither has it."""
    prefixes = [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p] + [sys.prefix]
    for prefix in prefixes:
        candidate = Path(prefix, "share", *parts)
        if candidate.is_dir():
            return candidate
    return None


def config_dir() -> Path:
    """The configuration directory: ``$TIFS_CONFIG_DIR``, the checkout's ``config/``, or an installed share."""
    env = os.environ.get("TIFS_CONFIG_DIR")
    if env:
        return Path(env)
    local = repo_root() / "config"
    if local.is_dir():
        return local
    return installed_share("tifs_vss", "config") or local


def resolve(path: str | os.PathLike) -> Path:
    """A config path as given if it exists, else relative to :func:`config_dir`."""
    p = Path(path)
    if p.exists() or p.is_absolute():
        return p
    return config_dir() / p


# libyaml's safe loader where PyYAML has it: the pure-Python one took a third of a node's start-up
_YAML_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


def load_yaml(path: str | os.PathLike) -> dict:
    """Read a YAML mapping, turning every failure into a one-line :class:`ConfigError`."""
    p = resolve(path)
    try:
        text = p.read_text()
    except FileNotFoundError:
        raise ConfigError(p, "", None, "an existing YAML file") from None
    except OSError as exc:
        raise ConfigError(p, "", None, f"a readable file ({exc.strerror})") from None
    try:
        data = yaml.load(text, Loader=_YAML_LOADER)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1} column {mark.column + 1}" if mark else "somewhere"
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ConfigError(p, "", f"malformed YAML at {where}: {problem}", "well-formed YAML") from None
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(p, "", type(data).__name__, "a mapping at the top level")
    return data


def _is_number(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


class Section:
    """A mapping of a config file, read key by key with checks; unknown keys are reported by :meth:`finish`."""

    def __init__(self, data: dict, file: str | os.PathLike | None, prefix: str = ""):
        if not isinstance(data, dict):
            raise ConfigError(file, prefix, type(data).__name__, "a mapping")
        self._data = data
        self.file = str(file) if file is not None else "<config>"
        self.prefix = prefix
        self._used: set[str] = set()
        self._children: list[Section] = []

    @classmethod
    def open(cls, path: str | os.PathLike) -> Section:
        """Load a YAML file as a top-level section."""
        p = resolve(path)
        return cls(load_yaml(p), p)

    # -- helpers -----------------------------------------------------------------------------------------
    def key(self, name: str) -> str:
        """Dotted key path of ``name`` in this section, for messages."""
        return f"{self.prefix}.{name}" if self.prefix else name

    def error(self, name: str, value: Any, expected: str) -> ConfigError:
        """A :class:`ConfigError` for ``name`` of this section."""
        return ConfigError(self.file, self.key(name), value, expected)

    def has(self, name: str) -> bool:
        return name in self._data

    def keys(self) -> list[str]:
        return list(self._data)

    def _get(self, name: str, default: Any, required: bool) -> Any:
        if name not in self._data:
            if required:
                raise self.error(name, "<missing>", "this key to be present")
            return default
        self._used.add(name)
        return self._data[name]

    def skip(self, *names: str) -> None:
        """Mark keys as read (documentation keys such as ``notes``)."""
        self._used.update(n for n in names if n in self._data)

    # -- readers -----------------------------------------------------------------------------------------
    def section(self, name: str, required: bool = True) -> Section:
        raw = self._get(name, {}, required)
        child = Section(raw if raw is not None else {}, self.file, self.key(name))
        self._children.append(child)
        return child

    def sections(self) -> Iterator[tuple[str, Section]]:
        """Every child mapping of this section, in file order."""
        for name in list(self._data):
            yield name, self.section(name)

    def quantity(
        self,
        name: str,
        dimension: str,
        *,
        required: bool = True,
        default: float | None = None,
        default_unit: str | None = None,
        bounds: tuple[float | None, float | None] | None = None,
        bounds_unit: str | None = None,
        allow_nan: bool = False,
    ) -> Quantity:
        """Read a value with a unit, check its dimension and ranges, return it in SI.

        ``bounds`` (in ``bounds_unit``) are hard limits stated by the code, checked on top of the
        ``min``/``max`` written in the file.
        """
        key = self.key(name)
        raw = self._get(name, None, required and default is None)
        if raw is None:
            unit = default_unit or _si_unit(dimension)
            return Quantity(units.to_si(default, unit), unit, default, None, None, "default", "", key)
        if _is_number(raw):
            if dimension != "dimensionless":
                raise self.error(name, raw, f"a mapping {{value: ..., unit: <{dimension} unit>}}")
            raw = {"value": raw, "unit": "1"}
        if not isinstance(raw, dict):
            raise self.error(name, raw, f"a mapping {{value: ..., unit: <{dimension} unit>}}")
        extra = set(raw) - _QUANTITY_KEYS
        if extra:
            raise self.error(name, sorted(extra), f"only the keys {sorted(_QUANTITY_KEYS)}")
        if "value" not in raw:
            raise self.error(name, raw, "a 'value' key")
        value = raw["value"]
        if isinstance(value, str) and value.strip().lower() in {"nan", ".nan"}:
            value = math.nan
        if not _is_number(value):
            raise self.error(name, value, f"a number ({dimension})")
        value = float(value)
        unit = raw.get("unit", "1" if dimension == "dimensionless" else None)
        if unit is None:
            raise self.error(name, raw, f"a 'unit' key ({dimension})")
        try:
            dim = units.dimension(str(unit))
        except KeyError:
            raise self.error(name, unit, f"a known unit of {dimension}") from None
        if dim != dimension:
            raise self.error(name, f"{value} {unit}", f"a {dimension} unit, not {dim}")
        if math.isnan(value) and not allow_nan:
            raise self.error(name, value, "a finite number")
        if math.isinf(value):
            raise self.error(name, value, "a finite number")
        lo, hi = raw.get("min"), raw.get("max")
        for label, b in (("min", lo), ("max", hi)):
            if b is not None and not _is_number(b):
                raise self.error(f"{name}.{label}", b, "a number")
        if not math.isnan(value):
            if (lo is not None and value < lo) or (hi is not None and value > hi):
                raise self.error(name, f"{value:g} {unit}", f"a value in [{_fmt(lo, '-inf')}, {_fmt(hi)}] {unit}")
            if bounds is not None:
                bunit = bounds_unit or unit
                v = units.convert(value, unit, bunit)
                blo, bhi = bounds
                tol = 1e-9 * max(1.0, abs(v))
                if (blo is not None and v < blo - tol) or (bhi is not None and v > bhi + tol):
                    raise self.error(
                        name, f"{value:g} {unit}", f"a value in [{_fmt(blo, '-inf')}, {_fmt(bhi)}] {bunit}"
                    )
        return Quantity(
            value=units.to_si(value, unit),
            unit=str(unit),
            raw=value,
            min=None if lo is None else units.to_si(float(lo), unit),
            max=None if hi is None else units.to_si(float(hi), unit),
            source=str(raw.get("source", "")),
            description=str(raw.get("description", "")),
            key=key,
        )

    def si(self, name: str, dimension: str, **kw: Any) -> float:
        """Shorthand: :meth:`quantity` and return only the SI value."""
        return self.quantity(name, dimension, **kw).value

    def number(
        self,
        name: str,
        *,
        required: bool = True,
        default: float | None = None,
        bounds: tuple[float | None, float | None] = (None, None),
    ) -> float:
        """A plain dimensionless number (bare or as {value: ...})."""
        return self.quantity(name, "dimensionless", required=required, default=default, bounds=bounds).value

    def integer(
        self,
        name: str,
        *,
        required: bool = True,
        default: int | None = None,
        bounds: tuple[int | None, int | None] = (None, None),
    ) -> int:
        raw = self._get(name, default, required and default is None)
        written = raw if isinstance(raw, dict) else {}
        if isinstance(raw, dict) and "value" in raw:
            raw = raw["value"]
        if not isinstance(raw, int) or isinstance(raw, bool):
            raise self.error(name, raw, "an integer")
        lo, hi = bounds
        if (lo is not None and raw < lo) or (hi is not None and raw > hi):
            raise self.error(name, raw, f"an integer in [{_fmt(lo, '-inf')}, {_fmt(hi)}]")
        flo, fhi = written.get("min"), written.get("max")  # the range written in the file, as quantity() checks it
        if (flo is not None and raw < flo) or (fhi is not None and raw > fhi):
            raise self.error(name, raw, f"an integer in [{_fmt(flo, '-inf')}, {_fmt(fhi)}]")
        return raw

    def flag(self, name: str, *, required: bool = True, default: bool | None = None) -> bool:
        raw = self._get(name, default, required and default is None)
        if isinstance(raw, dict) and "value" in raw:
            raw = raw["value"]
        if not isinstance(raw, bool):
            raise self.error(name, raw, "true or false")
        return raw

    def text(self, name: str, *, required: bool = True, default: str | None = None) -> str:
        raw = self._get(name, default, required and default is None)
        if isinstance(raw, dict) and "value" in raw:
            raw = raw["value"]
        if not isinstance(raw, str):
            raise self.error(name, raw, "a string")
        return raw

    def choice(self, name: str, options: Sequence[str], *, required: bool = True, default: str | None = None) -> str:
        raw = self.text(name, required=required, default=default)
        if raw not in options:
            raise self.error(name, raw, f"one of {list(options)}")
        return raw

    def array(
        self,
        name: str,
        dimension: str,
        *,
        length: int | None = None,
        required: bool = True,
        default: Sequence[float] | None = None,
    ) -> list[float]:
        """A list of numbers with one unit: ``{value: [1, 2, 3], unit: ft}``. Returned in SI."""
        raw = self._get(name, None, required and default is None)
        if raw is None:
            return list(default or [])
        if not isinstance(raw, dict) or "value" not in raw:
            raise self.error(name, raw, f"a mapping {{value: [...], unit: <{dimension} unit>}}")
        values, unit = raw["value"], raw.get("unit", "1")
        if not isinstance(values, list) or not all(_is_number(v) for v in values):
            raise self.error(name, values, "a list of numbers")
        if length is not None and len(values) != length:
            raise self.error(name, values, f"a list of {length} numbers")
        try:
            dim = units.dimension(str(unit))
        except KeyError:
            raise self.error(name, unit, f"a known unit of {dimension}") from None
        if dim != dimension:
            raise self.error(name, unit, f"a {dimension} unit, not {dim}")
        if not all(math.isfinite(v) for v in values):
            raise self.error(name, values, "finite numbers")
        return [units.to_si(float(v), unit) for v in values]

    def raw(self, name: str, *, required: bool = True, default: Any = None) -> Any:
        """The value as YAML gave it, for structures the caller checks itself."""
        return self._get(name, default, required)

    def finish(self) -> None:
        """Raise on any key of this section or its children that was never read."""
        unknown = [k for k in self._data if k not in self._used]
        if unknown:
            raise self.error(unknown[0], self._data[unknown[0]], f"no such key (known here: {sorted(self._used)})")
        for child in self._children:
            child.finish()


def _si_unit(dimension: str) -> str:
    for name in units.known_units():
        if units.dimension(name) == dimension and units.to_si(1.0, name) == 1.0:
            return name
    raise KeyError(dimension)


def _fmt(x: float | None, missing: str = "inf") -> str:
    return missing if x is None else f"{x:g}"


def exit_on_config_error(func):
    """Decorator for entry points: a :class:`ConfigError` prints one line and exits with status 2."""

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        try:
            return func(*args, **kwargs)
        except ConfigError as exc:
            print(f"config error: {exc}", file=sys.stderr)
            raise SystemExit(ConfigError.exit_status) from None

    return wrapper
