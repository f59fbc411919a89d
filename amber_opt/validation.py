"""One check for every number a user gives: settings, sweep and solve arguments.

A bad value is refused with one line that names the argument, says what was expected (the
interval, the unit, whether None is allowed) and repeats what was given.
"""
from __future__ import annotations

import math

import numpy as np


def _interval(lo, hi, lo_open, hi_open) -> str:
    if lo is None and hi is None:
        return ""
    if hi is None:
        return f" {'>' if lo_open else '>='} {lo:g}"
    if lo is None:
        return f" {'<' if hi_open else '<='} {hi:g}"
    return f" in {'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"


def check_number(name: str, value, *, lo=None, hi=None, lo_open: bool = False, hi_open: bool = False,
                 integer: bool = False, allow_none: bool = False, unit: str = "", what: str | None = None):
    """``value`` if it is a finite number (an integer with ``integer``) within the bounds, or None
    with ``allow_none``; otherwise ``ValueError("name: expected ..., got ...")``. Booleans are not
    numbers here."""
    if value is None and allow_none:
        return None
    kind = what or ("an integer" if integer else "a number")
    expected = (kind + _interval(lo, hi, lo_open, hi_open) + (f" {unit}" if unit else "")
                + (" or None" if allow_none else ""))
    ok = (isinstance(value, (int, float, np.integer, np.floating))
          and not isinstance(value, (bool, np.bool_)))
    if ok and integer:
        ok = isinstance(value, (int, np.integer))
    if ok:
        v = float(value)
        ok = (math.isfinite(v) and (lo is None or (v > lo if lo_open else v >= lo))
              and (hi is None or (v < hi if hi_open else v <= hi)))
    if not ok:
        raise ValueError(f"{name}: expected {expected}, got {value!r}")
    return int(value) if integer else value


def check_choice(name: str, value, choices) -> str:
    """``value`` if it is one of ``choices``; otherwise ``ValueError`` naming them."""
    if not isinstance(value, str) or value not in choices:
        raise ValueError(f"{name}: expected one of {', '.join(repr(c) for c in choices)}, got {value!r}")
    return value


def check_bool(name: str, value) -> bool:
    if not isinstance(value, bool):
        raise ValueError(f"{name}: expected True or False, got {value!r}")
    return value
