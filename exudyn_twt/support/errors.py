"""The errors of the commands and their exit statuses (``twt: error: ...``).

A command raises `InputError` for a bad input (exit status 2, before anything is written)
and `RunFailure` for a computation that failed (exit 1); Ctrl-C is exit 130. They live
here, below every layer, so that runs and studies raise them without importing the
command line (`exudyn_twt.app.cli` catches them and prints the one line).
"""
from __future__ import annotations

import math
from typing import Any

__all__ = ["InputError", "RunFailure", "caused_by_interrupt", "one_line", "EXIT_FAILURE", "EXIT_INPUT",
           "EXIT_INTERRUPTED", "number_input", "positive_input"]

EXIT_FAILURE = 1
EXIT_INPUT = 2
EXIT_INTERRUPTED = 130


class InputError(ValueError):
    """A bad command input (option value, file, name, output folder); exit status 2.

    Raised before a command writes anything. The message is one line and names the
    option (e.g. ``--duration``).
    """


class RunFailure(RuntimeError):
    """The computation of a command failed (exit status 1); the message is one line."""


def caused_by_interrupt(exc: BaseException) -> bool:
    """True if ``exc`` is a ``KeyboardInterrupt`` or was raised because of one (its
    ``__cause__`` / ``__context__`` chain holds one). Ctrl-C while a compiled kernel runs can
    reach Python as a ``SystemError`` ("... returned a result with an exception set") chained
    to the ``KeyboardInterrupt``, not as the interrupt itself."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return True
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return False


def one_line(text: str, limit: int = 600) -> str:
    """Collapse ``text`` to one line of at most ``limit`` characters."""
    s = " ".join(str(text).split())
    return s if len(s) <= limit else s[: limit - 3] + "..."


def number_input(name: str, value: Any) -> float:
    """``value`` as a finite float; `InputError` naming the option ``name`` if it is not one."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(x):
        raise InputError(f"{name} must be a finite number, got {value!r}")
    return x


def positive_input(name: str, value: Any, unit: str = "s") -> float:
    """``value`` as a finite float > 0 (in ``unit``, for the message); `InputError` naming
    the option ``name`` otherwise."""
    x = number_input(name, value)
    if x <= 0.0:
        raise InputError(f"{name} must be > 0 {unit}, got {value!r}".rstrip())
    return x
