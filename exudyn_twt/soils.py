"""Deprecated import path: `exudyn_twt.soils` is `exudyn_twt.terramechanics.soils` (the same module object).

The package is laid out by domain (docs/architecture.md); this path keeps working, with one
DeprecationWarning, and will be removed in a later version.
"""
import importlib
import sys
import warnings

if __name__ == "__main__":       # python -m exudyn_twt.soils
    import runpy
    warnings.warn("python -m exudyn_twt.soils is deprecated: python -m exudyn_twt.terramechanics.soils", DeprecationWarning, stacklevel=1)
    runpy.run_module("exudyn_twt.terramechanics.soils", run_name="__main__", alter_sys=True)
else:
    warnings.warn("exudyn_twt.soils is deprecated: import exudyn_twt.terramechanics.soils", DeprecationWarning, stacklevel=2)
    sys.modules[__name__] = importlib.import_module("exudyn_twt.terramechanics.soils")
