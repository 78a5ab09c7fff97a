"""Where the package finds its data files (vehicles, soils, courses).

Models are data, not code: they live in the repository's top-level ``models/`` folder.
Set the environment variable ``EXUDYN_TWT_MODELS`` to use another folder.
"""
from __future__ import annotations

import os
from pathlib import Path


def models_dir() -> Path:
    """Return the folder holding the model data files (``models/``)."""
    env = os.environ.get("EXUDYN_TWT_MODELS")
    if env:
        return Path(env)
    return Path(__file__).resolve().parent.parent / "models"
