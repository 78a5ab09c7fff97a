"""Results folders: which earlier results a folder holds, and whether a command may write
into it (the house rule: files already on disk are never lost; a second run into a folder
with results is refused without ``--overwrite``)."""
from __future__ import annotations

import os
from pathlib import Path
from typing import Callable, Iterable

from exudyn_twt.support.errors import InputError

__all__ = ["files_in", "check_out_folder"]


def files_in(out: str | Path, names: Iterable[str], patterns: Iterable[str] = ()) -> list[Path]:
    """The files in the folder ``out`` named ``names`` or matching the glob ``patterns``
    (sorted per pattern; empty if ``out`` is not a folder): what a command's earlier
    results there are."""
    out = Path(out)
    if not out.is_dir():
        return []
    found = [out / n for n in names if (out / n).exists()]
    for pattern in patterns:
        found += sorted(out.glob(pattern))
    return found


def check_out_folder(out: str | Path, overwrite: bool = False, *,
                     earlier: Callable[[Path], list[Path]], what: str = "an earlier run") -> Path:
    """Check that a run may write its results into ``out``, without touching it.

    Parameters
    ----------
    out : str or pathlib.Path
        The results folder; it is created by the run if it does not exist.
    overwrite : bool
        Allow replacing an earlier run's results in ``out``.
    earlier : callable
        ``earlier(out) -> list of Path``: the files that count as earlier results (for
        ``twt run`` :func:`exudyn_twt.runs.run.earlier_results`; each command passes its own,
        often ``lambda p: files_in(p, RESULT_FILES)``).
    what : str
        Whose results they are, for the message.

    Returns
    -------
    pathlib.Path

    Raises
    ------
    InputError
        If ``out`` is a file, cannot be created or written, or holds an earlier run's
        results and ``overwrite`` is False.
    """
    if out is None or str(out).strip() == "":
        raise InputError("--out must name a folder")
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {out}: exists and is not a folder")
    probe = out
    while not probe.exists():
        if probe.parent == probe:
            break
        probe = probe.parent
    if not probe.is_dir():
        raise InputError(f"--out {out}: {probe} is not a folder")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise InputError(f"--out {out}: no permission to write in {probe}")
    old = earlier(out)
    if old and not overwrite:
        names = ", ".join(p.name for p in old[:3]) + (", ..." if len(old) > 3 else "")
        raise InputError(f"--out {out} already holds the results of {what} ({names}); choose another "
                         f"folder or pass --overwrite to replace them")
    return out
