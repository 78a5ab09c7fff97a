"""Checks of the arguments of the public API (a ValueError naming the owner and the
parameter), shared by the element and the soil models."""
from __future__ import annotations

from typing import Any

__all__ = ["require_number"]


def require_number(owner: str, name: str, value: Any) -> float:
    """``value`` as a float; a ValueError naming ``owner``'s parameter ``name`` if it is not a
    real number (strings, None and booleans are refused, not converted)."""
    if isinstance(value, (bool, str, bytes)) or value is None:
        raise ValueError(f"{owner}: {name} must be a number, got {value!r}")
    try:
        return float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{owner}: {name} must be a number, got {value!r}") from None
