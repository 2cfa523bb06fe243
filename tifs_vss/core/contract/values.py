"""How a value leaves a function or a block: a Python scalar for one run, an array for an ensemble (one value per
member). Numpy scalars are about ten times slower than floats in the arithmetic of the next block."""

from __future__ import annotations

from typing import Any

import numpy as np


def scalar_or_array(x: Any, dtype: Any = None) -> Any:
    """A Python float for a 0-d value, else the value as an array (of ``dtype``, if given; no copy when it is one)."""
    if type(x) is float:
        return x
    a = np.asarray(x, dtype=dtype)
    return float(a) if a.ndim == 0 else a


def record_value(x: Any) -> Any:
    """A record's field: a 0-d value as the Python scalar of its own type (a bool stays a bool, a uint8 an int),
    else a copy of the array, so that a record never shares memory with a block's state."""
    a = np.asarray(x)
    return a.copy() if a.ndim else a.item()
