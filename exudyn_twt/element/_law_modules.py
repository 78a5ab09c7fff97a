"""Keep numba's disk cache of the kernels current when a law module they call changes.

numba keys a cached kernel on its own source file only (this numba: a hash of the file's
bytes; older ones: its time stamp and size), not on a compiled function it calls in another
file: after an edit of `exudyn_twt.element._element_laws` or
`exudyn_twt.terramechanics._soil_laws` a kernel of `_fast.py` would still load its old
machine code with the old law inlined, also after an upgrade of the package that leaves
`_fast.py` itself unchanged (numba's cache files survive a reinstall). `_fast.py` and
`_kernels.py` therefore declare, before their kernels, the law modules they call
(:func:`declare_law_modules`): the source stamp numba keeps for a kernel of theirs then also
holds the laws' own stamps, so a changed law recompiles the kernels that inline it.
"""
from __future__ import annotations

import importlib.util
import os
from pathlib import Path
from typing import Iterable

from numba.core import caching

_LAWS_OF: dict[str, tuple[Path, ...]] = {}     # kernel file (real path) -> its law modules' files


def _law_file(folder: Path, name: str) -> Path:
    """The source file of a law module: a dotted module name
    (``exudyn_twt.terramechanics._soil_laws``) found by the import system without importing
    it, or a bare name beside the kernel file."""
    if "." not in name:
        return folder / f"{name}.py"
    spec = importlib.util.find_spec(name)
    if spec is None or spec.origin is None:
        raise ModuleNotFoundError(f"law module {name} not found")
    return Path(spec.origin)


def law_stamp(path: Path) -> tuple:
    """Stamp of a law module's source: its size and the SHA-256 of its bytes."""
    st = os.stat(path)
    return (path.name, st.st_size, caching._hash_source_file(str(path), st.st_mtime, st.st_size))


# numba's locator of cache files backed by a source file (private API, numba 0.60-0.68); without
# it (another numba) the kernels keep numba's own stamp, and the warning says the guard is off
_MIXIN = getattr(caching, "_SourceFileBackedLocatorMixin", None)
_numba_stamp = getattr(_MIXIN, "get_source_stamp", None)


def _stamp_with_laws(self) -> object:
    stamp = _numba_stamp(self)
    laws = _LAWS_OF.get(os.path.realpath(self._py_file))
    if not laws:
        return stamp
    return (stamp,) + tuple(law_stamp(p) for p in laws)


if _numba_stamp is not None and hasattr(caching, "_hash_source_file"):
    _MIXIN.get_source_stamp = _stamp_with_laws
else:                                   # pragma: no cover (another numba)
    import warnings
    warnings.warn("exudyn_twt: this numba has no _SourceFileBackedLocatorMixin.get_source_stamp: a changed law "
                  "module will not recompile cached kernels (clear the numba cache after editing one)",
                  RuntimeWarning, stacklevel=2)


def declare_law_modules(kernel_file: str, law_modules: Iterable[str]) -> tuple[Path, ...]:
    """Make numba's cache of the kernels in ``kernel_file`` depend on the law modules they call.

    Call it at import, before the kernels are declared (numba takes a kernel's source stamp
    when its ``@njit(cache=True)`` decorator runs).

    Parameters
    ----------
    kernel_file : str
        Path of the module whose kernels call the laws (its ``__file__``).
    law_modules : iterable of str
        The law modules: dotted module names (``"exudyn_twt.terramechanics._soil_laws"``) or
        bare names of modules in the same folder (``"_element_laws"``).

    Returns
    -------
    tuple of pathlib.Path
        The law modules' files.

    Raises
    ------
    ModuleNotFoundError
        For a law module that does not exist (a misspelt name must not switch the guard off).
    """
    folder = Path(kernel_file).parent
    files = tuple(_law_file(folder, name) for name in law_modules)
    for f in files:
        if not f.exists():
            raise ModuleNotFoundError(f"law module file {f} not found")
    _LAWS_OF[os.path.realpath(kernel_file)] = files
    return files
