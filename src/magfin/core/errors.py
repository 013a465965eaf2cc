"""The one error type magfin raises for bad designs and bad arguments."""

from __future__ import annotations

import math
from typing import Any


class MagfinError(ValueError):
    """A design or argument that magfin refuses.

    The message names the parameter, the value given and what is allowed; the CLI prints it on
    one line and exits with status 2.

    Parameters
    ----------
    parameter : str
        Name of the offending parameter, as the user wrote it (e.g. ``"mass"``, ``"--t-end"``).
    value : Any
        The value given.
    allowed : str
        What would have been accepted, in words (e.g. ``"a finite number > 0 (kg)"``).
    """

    def __init__(self, parameter: str, value: Any, allowed: str) -> None:
        self.parameter = parameter
        self.value = value
        self.allowed = allowed
        super().__init__(f"{parameter} = {_short(value)} is not allowed: expected {allowed}")

    def __reduce__(self) -> tuple[Any, tuple[Any, str, Any, str]]:
        """Pickle by the three arguments (an error raised in a worker process reaches its
        parent as itself; the default pickles the message alone, which this ``__init__``
        cannot take, nor a subclass's own).

        Returns
        -------
        (callable, tuple)
            :func:`_rebuild` and (class, parameter, value, allowed).
        """
        return (_rebuild, (type(self), self.parameter, self.value, self.allowed))

    def renamed(self, names: dict[str, str]) -> MagfinError:
        """The same error naming the parameter as the caller knows it (e.g. a CLI flag).

        Parameters
        ----------
        names : dict of str to str
            Internal parameter name -> the name the caller uses; names not listed stay.

        Returns
        -------
        MagfinError
            A new error with the same value and allowed range.
        """
        return MagfinError(names.get(self.parameter, self.parameter), self.value, self.allowed)


def _short(value: Any, limit: int = 120) -> str:
    """``repr(value)``, or for a long sequence its first and last items and its length (one
    readable line, not the thousand positions of an orbit)."""
    text = repr(value)
    if len(text) <= limit:
        return text
    try:
        items = list(value)
    except TypeError:
        return text[:limit] + "..."
    if len(items) > 2:
        return f"[{items[0]!r}, ..., {items[-1]!r}] ({len(items)} values)"
    return text[:limit] + "..."


def _rebuild(cls: type[MagfinError], parameter: str, value: Any, allowed: str) -> MagfinError:
    """A pickled :class:`MagfinError` (or subclass) with its parameter, value and range."""
    err = cls.__new__(cls)
    MagfinError.__init__(err, parameter, value, allowed)
    return err


def check_finite(name: str, value: Any, *, positive: bool = False, nonnegative: bool = False,
                 unit: str = "") -> float:
    """Return ``value`` as a float, or raise :class:`MagfinError` naming ``name``.

    Parameters
    ----------
    name : str
        Parameter name used in the message.
    value : Any
        Value to check; bools and non-numbers are refused.
    positive, nonnegative : bool
        Require ``value > 0`` or ``value >= 0``.
    unit : str
        Unit shown in the message, e.g. ``"m"``.

    Returns
    -------
    float
        ``value``, in the unit ``unit``.
    """
    if not isinstance(value, bool) and isinstance(value, (int, float)):
        v = float(value)
        if math.isfinite(v) and not ((positive and v <= 0) or (nonnegative and v < 0)):
            return v  # the message is built only for a value refused (models are built often)
    suffix = f" ({unit})" if unit else ""
    if positive:
        want = f"a finite number > 0{suffix}"
    elif nonnegative:
        want = f"a finite number >= 0{suffix}"
    else:
        want = f"a finite number{suffix}"
    raise MagfinError(name, value, want)
