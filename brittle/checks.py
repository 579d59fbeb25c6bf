"""Input validation: every refusal names the parameter, its value and what is allowed."""
from __future__ import annotations

import math
import tempfile
import warnings
from pathlib import Path

import numpy as np

# physical ranges of the quantities a user gives (SI): a value outside them is a unit
# mistake (E = 30 meant as GPa) or beyond anything a rock test reaches; the Python API,
# the command line and the scene files check the same table
PHYSICAL = {"E": (1e6, 1e13, "Pa"), "rho": (100.0, 1e5, "kg/m^3"), "thickness": (1e-6, 100.0, "m"),
            "fracture_energy": (0.0, 1e7, "J/m^2"), "pressure": (-1e10, 1e10, "Pa")}


# the most steps one request may take: 10^9 steps of even a small scene (~1 us a disc-step,
# 1000 discs) are ~12 days; a count beyond it is a unit slip (a strain rate, a safety factor)
MAX_STEPS = 10**9


class InputError(ValueError):
    """Bad input: the message names the parameter, the value and the allowed range."""


class BrittleWarning(UserWarning):
    """Input that runs but is suspect (the measure that tripped it in the message); the
    command line prints each on one line and lists them under "warnings" in --json."""


def warn(message: str) -> None:
    """Warn the user (BrittleWarning) about the caller's input."""
    warnings.warn(message, BrittleWarning, stacklevel=3)


def finite(name: str, value) -> float:
    """Return float(value) if it is a finite number (not a bool or a string), else raise InputError."""
    if isinstance(value, (bool, np.bool_, str, bytes)):  # float() would take True or "3"
        raise InputError(f"{name}={value!r} is not a number")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name}={value!r} is not a number") from None
    if not math.isfinite(v):
        raise InputError(f"{name}={value!r} must be a finite number")
    return v


def positive(name: str, value) -> float:
    """Return float(value) if > 0, else raise InputError."""
    v = finite(name, value)
    if v <= 0.0:
        raise InputError(f"{name}={value!r} must be > 0")
    return v


def non_negative(name: str, value) -> float:
    v = finite(name, value)
    if v < 0.0:
        raise InputError(f"{name}={value!r} must be >= 0")
    return v


def in_range(name: str, value, lo: float, hi: float, *, lo_open=False, hi_open=False) -> float:
    """Return float(value) if it lies in the interval [lo, hi] (ends open on request)."""
    v = finite(name, value)
    below = v <= lo if lo_open else v < lo
    above = v >= hi if hi_open else v > hi
    if below or above:
        lb = "(" if lo_open else "["
        rb = ")" if hi_open else "]"
        raise InputError(f"{name}={value!r} is outside the allowed range {lb}{lo:g}, {hi:g}{rb}")
    return v


def positive_int(name: str, value, minimum: int = 1) -> int:
    try:
        ok = not isinstance(value, bool) and int(value) == value
    except (TypeError, ValueError, OverflowError):
        ok = False
    if not ok:
        raise InputError(f"{name}={value!r} must be an integer >= {minimum}")
    v = int(value)
    if v < minimum:
        raise InputError(f"{name}={value!r} must be an integer >= {minimum}")
    return v


def choice(name: str, value, allowed) -> str:
    if value not in allowed:
        raise InputError(f"{name}={value!r} is not one of {', '.join(map(repr, allowed))}")
    return value


def writable_folder(name: str, path) -> Path:
    """The folder `path`, created if it is not there; refused when a file stands in its
    way or it cannot be written (checked by writing a probe file into it)."""
    folder = Path(path)
    for part in (folder, *folder.parents):
        if part.exists():
            if not part.is_dir():
                raise InputError(f"{name}={str(path)!r}: {str(part)!r} is a file, not a folder; allowed: a folder "
                                 "that exists or can be created")
            break
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as exc:
        raise InputError(f"{name}={str(path)!r}: cannot write there ({exc.strerror}); allowed: a writable "
                         "folder") from None
    return folder


def physical(name: str, value, quantity: str | None = None) -> float:
    """value (finite) within PHYSICAL[quantity or name], else refused naming the range in SI."""
    lo, hi, unit = PHYSICAL[quantity or name]
    v = finite(name, value)
    if not lo <= v <= hi:
        raise InputError(f"{name}={v!r} is outside the allowed range [{lo:g}, {hi:g}] {unit} (values are SI)")
    return v


class TooManySteps(InputError):
    """A request of more than MAX_STEPS steps (step_count)."""


def step_count(what: str, steps, dt: float) -> int:
    """`steps` (what asked for them, in the user's words) if at most MAX_STEPS, else refused
    (TooManySteps) with the count and the time step."""
    if not steps <= MAX_STEPS:
        raise TooManySteps(f"{what} needs {float(steps):.3g} steps of dt = {dt:.3g} s, more than the {MAX_STEPS:.0e} "
                         "allowed (weeks of computing)")
    return int(steps)


def distinct(name: str, values) -> list:
    """values (a list the user gave) if none repeats, else refused naming the repeat."""
    values = list(values)
    for k, v in enumerate(values):
        if v in values[:k]:
            raise InputError(f"{name}={values!r}: {v!r} is given twice; allowed: distinct values")
    return values
