"""Argument checks shared by every module: one integer check, one number check, one choice.

Each raises ``ValueError`` naming the parameter, the value and what is allowed, so that a bad
argument reads the same wherever it is given.
"""

from __future__ import annotations

import math
import numbers


def plain(value):
    """A numpy scalar or 0-d array as the Python number it holds; anything else unchanged."""
    item = getattr(value, "item", None)
    if callable(item) and getattr(value, "shape", None) == ():
        return item()
    return value


def shown(value) -> str:
    """``value`` as a message shows it: a numpy scalar as the plain number it holds (numpy 2's
    repr is ``np.float64(-1.0)``), anything else as its ``repr``."""
    return repr(plain(value))


def allowed_range(lo=None, hi=None, lo_open=False, hi_open=False) -> str:
    """``[lo, hi)``-style text of a range (``None`` is unbounded)."""
    left = "(" if lo_open or lo is None else "["
    right = ")" if hi_open or hi is None else "]"
    return f"{left}{'-inf' if lo is None else lo}, {'inf' if hi is None else hi}{right}"


def number(name: str, value, lo=None, hi=None, *, lo_open=False, hi_open=False) -> float:
    """``value`` as a float if it is a finite real number in the range, else ``ValueError``."""
    allowed = allowed_range(lo, hi, lo_open, hi_open)
    value = plain(value)
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name} = {value!r} is not a number; allowed range {allowed}")
    if not math.isfinite(value):
        raise ValueError(f"{name} = {shown(value)} is not finite; allowed range {allowed}")
    below = lo is not None and (value < lo or (lo_open and value == lo))
    above = hi is not None and (value > hi or (hi_open and value == hi))
    if below or above:
        raise ValueError(f"{name} = {shown(value)} is outside the allowed range {allowed}")
    return float(value)


def integer(name: str, value, lo=None, hi=None) -> int:
    """``value`` as an int if it is a whole number in ``[lo, hi]`` (``3.0`` counts, ``True``
    does not), else ``ValueError``."""
    allowed = allowed_range(lo, hi)
    value = plain(value)
    whole = isinstance(value, numbers.Integral) or (
        isinstance(value, numbers.Real) and math.isfinite(value) and float(value).is_integer())
    if isinstance(value, bool) or not whole:
        raise ValueError(f"{name} = {shown(value)} is not an integer; allowed range {allowed}")
    number(name, value, lo, hi)
    return int(value)


def choice(name: str, value, allowed):
    """``value`` if it is one of ``allowed``, else ``ValueError`` listing them."""
    if value not in tuple(allowed):
        raise ValueError(f"{name} = {value!r} is not one of {tuple(allowed)}")
    return value
