"""Deprecated import path: `exudyn_twt.dbp` is `exudyn_twt.studies.dbp` (the same module object).

The package is laid out by domain (docs/architecture.md); this path keeps working, with one
DeprecationWarning, and will be removed in a later version.
"""
import importlib
import sys
import warnings

if __name__ == "__main__":       # python -m exudyn_twt.dbp
    import runpy
    warnings.warn("python -m exudyn_twt.dbp is deprecated: python -m exudyn_twt.studies.dbp", DeprecationWarning, stacklevel=1)
    runpy.run_module("exudyn_twt.studies.dbp", run_name="__main__", alter_sys=True)
else:
    warnings.warn("exudyn_twt.dbp is deprecated: import exudyn_twt.studies.dbp", DeprecationWarning, stacklevel=2)
    sys.modules[__name__] = importlib.import_module("exudyn_twt.studies.dbp")
