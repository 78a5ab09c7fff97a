"""Where the package finds its data files (vehicles, soils, courses).

Models are data, not code: they live in the repository's top-level ``models/`` folder,
and a built package (wheel, ``pip install .``) carries a copy of that folder as
``exudyn_twt/models`` (``package_dir`` in ``setup.cfg``). :func:`models_dir` looks, in
this order, at:

1. the folder named by the environment variable ``EXUDYN_TWT_MODELS``;
2. ``exudyn_twt/models`` beside the installed package (a non-editable install);
3. ``models/`` at the top of the source tree (a clone, an editable install).
"""
from __future__ import annotations

import os
from pathlib import Path

ENV_VAR = "EXUDYN_TWT_MODELS"
"""Environment variable that names another models folder."""

_SUBFOLDERS = ("soils", "vehicles", "courses")


def _is_models_dir(path: Path) -> bool:
    return path.is_dir() and any((path / sub).is_dir() for sub in _SUBFOLDERS)


def candidates() -> list[Path]:
    """The folders :func:`models_dir` considers, in order (the environment variable first, if set)."""
    here = Path(__file__).resolve().parent.parent   # the package folder
    found = []
    env = os.environ.get(ENV_VAR)
    if env:
        found.append(Path(env))
    found += [here / "models", here.parent / "models"]
    return found


def models_dir() -> Path:
    """Return the folder holding the model data files (``soils/``, ``vehicles/``, ``courses/``).

    Returns
    -------
    pathlib.Path
        ``$EXUDYN_TWT_MODELS`` if set (as given, even if it does not exist, so that a
        wrong setting shows in the error messages), else the installed copy
        ``exudyn_twt/models``, else the source tree's ``models/``. If neither exists,
        the source-tree path (the error messages then name it).
    """
    env = os.environ.get(ENV_VAR)
    if env:
        return Path(env)
    installed, source = candidates()[-2:]
    if _is_models_dir(installed):
        return installed
    return source
