"""Keep numba's disk cache of the kernels current when a law module changes.

numba invalidates a cached kernel when the kernel's own source file changes, not when a
compiled function it calls in another module does: after an edit of
`exudyn_twt.element._element_laws` a kernel of `_fast.py` would still load its old machine code, with
the old law inlined. `_fast.py` and `_kernels.py` therefore call :func:`refresh_kernel_cache`
at import, before their kernels are declared, with the law modules they call
(``_LAW_MODULES``): a law module newer than the kernel file makes the kernel file newer
(`os.utime`), and numba compiles its kernels again.
"""
from __future__ import annotations

import importlib.util
import os
from pathlib import Path
from typing import Iterable


def _law_file(folder: Path, name: str) -> Path:
    """The source file of a law module: a dotted module name (``exudyn_twt.terramechanics._soil_laws``) found
    by the import system without importing it, or a bare name beside the kernel file."""
    if "." not in name:
        return folder / f"{name}.py"
    spec = importlib.util.find_spec(name)
    if spec is None or spec.origin is None:
        raise OSError(f"no module {name}")
    return Path(spec.origin)


def refresh_kernel_cache(kernel_file: str, law_modules: Iterable[str]) -> bool:
    """Touch ``kernel_file`` if a law module beside it is newer (numba then recompiles its kernels).

    Parameters
    ----------
    kernel_file : str
        Path of the module whose kernels call the laws (its ``__file__``).
    law_modules : iterable of str
        The law modules: dotted module names (``"exudyn_twt.terramechanics._soil_laws"``) or bare names of
        modules in the same folder (``"_element_laws"`` for ``_element_laws.py``); a missing
        one is skipped.

    Returns
    -------
    bool
        True if the kernel file was touched. A read-only install (nothing can be touched,
        and nothing there is edited either) returns False.
    """
    folder = Path(kernel_file).parent
    try:
        stamp = os.stat(kernel_file).st_mtime
    except OSError:
        return False
    newest = stamp
    for name in law_modules:
        try:
            newest = max(newest, os.stat(_law_file(folder, name)).st_mtime)
        except OSError:
            continue
    if newest <= stamp:
        return False
    try:
        os.utime(kernel_file)
    except OSError:
        return False
    return True
