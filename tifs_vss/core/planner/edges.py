"""Edges of the envelope: walk a parameter away from the nominal point, refine each limit's zero crossing by root
finding; the nearest crossing is the edge and names the limit."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import optimize

from ..physics import trim

_FAILURES = (trim.TrimError, ValueError, ArithmeticError, np.linalg.LinAlgError)


@dataclass(frozen=True)
class Edge:
    """Where a one-parameter search leaves the envelope: the parameter value and the limit reached first."""

    value: float
    limit: str
    inside: bool = True  # False: the nominal point itself is outside (``limit`` lists what it violates)


def crossings(
    margins: Callable[[float], Mapping[str, float]],
    s0: float,
    end: float,
    n: int,
    *,
    xtol: float,
    stop_at_first: bool = False,
) -> tuple[dict[str, float], list[tuple[float, dict]]]:
    """Walk from ``s0`` to ``end`` on ``n`` steps; for every limit, the first value of the parameter where its
    margin falls below zero (refined by brentq), and the samples. A point whose margins cannot be computed
    (no trim) ends the walk with a ``no_trim`` crossing, located by bisection. ``stop_at_first`` ends the walk
    at the first interval with any crossing (for the expensive trim sweeps)."""
    cache: dict[float, dict] = {}

    def m(s):
        if s not in cache:
            cache[s] = {k: float(v) for k, v in margins(s).items()}
        return cache[s]

    out: dict[str, float] = {}
    samples = [(s0, m(s0))]
    grid = np.linspace(s0, end, n + 1)[1:]
    prev = s0
    failed = False
    for s in grid:
        try:
            ms = m(float(s))
        except _FAILURES:
            a, b = prev, float(s)
            for _ in range(7):  # 1/128 of a grid step: enough to place a failure, and failing trims are slow
                mid = 0.5 * (a + b)
                try:
                    m(mid)
                    a = mid
                except _FAILURES:
                    b = mid
            out.setdefault("no_trim", a)
            failed = True
            if a == prev:
                break
            s, ms = a, m(a)  # the last computable point: limits crossed before it still count
        samples.append((float(s), ms))
        pm = m(prev)
        for k, v in ms.items():
            if k in out:
                continue
            a_val = pm.get(k, math.nan)
            if not v >= 0.0 and a_val >= 0.0:
                if math.isfinite(v):
                    out[k] = float(optimize.brentq(lambda x, k=k: m(x)[k], prev, float(s), xtol=xtol))
                else:
                    out[k] = float(s)
        if failed or (stop_at_first and out):
            break
        prev = float(s)
    return out, samples


def edge_from(crossed: Mapping[str, float], s0: float, end: float) -> Edge:
    """The crossing nearest to ``s0`` (the governing limit), or the search end."""
    if not crossed:
        return Edge(end, "search_end")
    k = min(crossed, key=lambda key: abs(crossed[key] - s0))
    return Edge(crossed[k], k)


def find_edges(
    margins: Callable[[float], Mapping[str, float]],
    s0: float,
    lo: float,
    hi: float,
    n: int,
    *,
    xtol: float,
    stop_at_first: bool = False,
    guess: tuple[float, float] | None = None,
) -> dict[str, Any]:
    """Both edges of the envelope along a parameter from the nominal ``s0``: ``lower``/``upper`` Edges, the
    per-limit crossings of each side and the samples (sorted). ``guess`` (lower, upper), e.g. the report
    method's edges for a trim sweep, concentrates the grid there first (trims far outside the envelope fail,
    slowly); the search continues to ``lo``/``hi`` if nothing is crossed near the guess."""
    base = {k: float(v) for k, v in margins(s0).items()}
    bad = sorted(k for k, v in base.items() if not v >= 0.0)
    if bad:
        e = Edge(s0, ",".join(bad), inside=False)
        return {"lower": e, "upper": e, "lower_crossings": {}, "upper_crossings": {}, "samples": [(s0, base)]}
    n_side = max(2, n // 2)

    def side(end, g):
        near = end if g is None or not math.isfinite(g) else s0 + 1.3 * (g - s0)
        if (end - s0) * (near - s0) <= 0 or abs(near - s0) >= abs(end - s0):
            near = end
        c, smp = crossings(margins, s0, near, n_side, xtol=xtol, stop_at_first=stop_at_first)
        if c or near == end:
            return c, smp
        c2, smp2 = crossings(margins, near, end, n_side, xtol=xtol, stop_at_first=stop_at_first)
        return c2, smp + smp2

    down, s_down = side(lo, guess[0] if guess else None)
    up, s_up = side(hi, guess[1] if guess else None)
    samples = sorted({s: v for s, v in s_down + s_up}.items())
    return {
        "lower": edge_from(down, s0, lo),
        "upper": edge_from(up, s0, hi),
        "lower_crossings": down,
        "upper_crossings": up,
        "samples": samples,
    }
