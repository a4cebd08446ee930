"""Input conversion and checking for the public boundary (one place for all of it).

Every public function converts its inputs here once; kernels behind it trust their
arguments. Messages name the argument, what was expected and what arrived.
"""

from __future__ import annotations

import math
import numbers
from typing import Any

import numpy as np

from .errors import InvalidInputError

__all__ = [
    "as_array",
    "as_states",
    "as_vec2",
    "describe",
    "finite_float",
    "nonnegative_float",
    "positive_float",
    "positive_int",
    "real_number",
]


def describe(value: Any) -> str:
    """A short description of what arrived, for error messages."""
    if isinstance(value, np.ndarray):
        if value.size <= 8:
            return f"array of shape {value.shape} {np.array2string(value, precision=4)}"
        return f"array of shape {value.shape}, dtype {value.dtype}"
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def _refuse_non_real(value: Any, name: str, expected: str) -> None:
    """Refuse strings, bytes and complex numbers before any float conversion.

    ``float("1.5")`` and ``np.asarray(["1.5"], dtype=float)`` parse text, and a complex
    value converts to its real part with only a warning: both would hide a caller's bug.
    """
    if isinstance(value, (str, bytes, complex, np.complexfloating, np.str_, np.bytes_)):
        raise InvalidInputError(f"{name}: expected {expected}, got {describe(value)}")


def _real_array(value: Any, name: str) -> np.ndarray:
    """``value`` as a float64 array; text, complex and non-numeric objects refused."""
    _refuse_non_real(value, name, "an array of numbers")
    try:
        raw = value if isinstance(value, np.ndarray) else np.asarray(value)
    except (TypeError, ValueError):  # e.g. ragged nested lists
        raise InvalidInputError(f"{name}: expected an array of numbers, got {describe(value)}") from None
    if raw.dtype.kind in "USVcMm" or (
        raw.dtype.kind == "O" and not all(isinstance(v, (numbers.Real, np.number)) for v in raw.flat)
    ):
        raise InvalidInputError(f"{name}: expected an array of numbers, got {describe(value)}")
    try:
        return np.asarray(raw, dtype=np.float64)
    except (TypeError, ValueError, OverflowError):
        raise InvalidInputError(f"{name}: expected an array of numbers, got {describe(value)}") from None


def as_array(value: Any, name: str, *, last: int | None = None, finite: bool = True) -> np.ndarray:
    """``value`` as a float64 array, optionally with a fixed last axis of length ``last``.

    Text (``"1.5"``), complex numbers and datetimes are refused, never parsed or truncated.
    """
    arr = _real_array(value, name)
    if last is not None and (arr.ndim == 0 or arr.shape[-1] != last):
        raise InvalidInputError(f"{name}: expected shape (..., {last}), got {arr.shape}")
    if finite and not np.all(np.isfinite(arr)):
        raise InvalidInputError(f"{name}: expected finite values (no NaN or inf), got {describe(arr)}")
    return arr


def _to_float(value: Any, name: str, expected: str) -> float:
    """``float(value)`` for one real number; text, complex and arrays of size != 1 refused."""
    _refuse_non_real(value, name, expected)
    if isinstance(value, np.ndarray) and value.dtype.kind not in "biuf":
        raise InvalidInputError(f"{name}: expected {expected}, got {describe(value)}")
    try:
        return float(value)
    except (TypeError, ValueError, OverflowError):
        raise InvalidInputError(f"{name}: expected {expected}, got {describe(value)}") from None


def as_states(value: Any, name: str) -> np.ndarray:
    """A batch of states ``[x, y, vx, vy]``: float64 array of shape (..., 4), all finite."""
    return as_array(value, name, last=4)


def as_vec2(value: Any, name: str) -> np.ndarray:
    """A single 2-vector, e.g. a position or velocity."""
    arr = as_array(value, name)
    if arr.shape != (2,):
        raise InvalidInputError(f"{name}: expected 2 numbers (x, y), got {describe(value)}")
    return arr


def real_number(value: Any, name: str, expected: str = "a number") -> float:
    """One real number as a float, any value (NaN and inf included); text and complex refused.

    For callers with their own range check; ``expected`` words the message.
    """
    return _to_float(value, name, expected)


def finite_float(value: Any, name: str) -> float:
    """One finite real number as a float (text and complex refused)."""
    out = _to_float(value, name, "a finite number")
    if not math.isfinite(out):
        raise InvalidInputError(f"{name}: expected a finite number, got {out!r}")
    return out


def positive_float(value: Any, name: str, *, allow_inf: bool = False) -> float:
    """One real number > 0 (finite unless ``allow_inf``)."""
    out = _to_float(value, name, "a number > 0")
    if not (out > 0.0) or (math.isinf(out) and not allow_inf):
        kind = "a number > 0" if allow_inf else "a finite number > 0"
        raise InvalidInputError(f"{name}: expected {kind}, got {out!r}")
    return out


def nonnegative_float(value: Any, name: str, *, allow_inf: bool = False) -> float:
    """One real number >= 0 (finite unless ``allow_inf``)."""
    out = _to_float(value, name, "a number >= 0")
    if not (out >= 0.0) or (math.isinf(out) and not allow_inf):
        kind = "a number >= 0" if allow_inf else "a finite number >= 0"
        raise InvalidInputError(f"{name}: expected {kind}, got {out!r}")
    return out


def positive_int(value: Any, name: str, *, minimum: int = 1, maximum: int | None = None) -> int:
    """One integer in ``[minimum, maximum]`` (bools and floats refused)."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise InvalidInputError(f"{name}: expected an integer >= {minimum}, got {describe(value)}")
    if value < minimum:
        raise InvalidInputError(f"{name}: expected an integer >= {minimum}, got {value}")
    if maximum is not None and value > maximum:
        raise InvalidInputError(f"{name}: expected an integer <= {maximum}, got {value}")
    return int(value)
