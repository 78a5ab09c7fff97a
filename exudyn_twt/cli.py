"""Deprecated import path: `exudyn_twt.cli` is `exudyn_twt.app.cli` (the same module object).

The package is laid out by domain (docs/architecture.md); this path keeps working, with one
DeprecationWarning, and will be removed in a later version.
"""
import importlib
import sys
import warnings

if __name__ == "__main__":       # python -m exudyn_twt.cli
    import runpy
    warnings.warn("python -m exudyn_twt.cli is deprecated: python -m exudyn_twt.app.cli", DeprecationWarning, stacklevel=1)
    runpy.run_module("exudyn_twt.app.cli", run_name="__main__", alter_sys=True)
else:
    warnings.warn("exudyn_twt.cli is deprecated: import exudyn_twt.app.cli", DeprecationWarning, stacklevel=2)
    sys.modules[__name__] = importlib.import_module("exudyn_twt.app.cli")
