"""Deprecated import path: `exudyn_twt.model_checks` is `exudyn_twt.adapter.model_checks` (the same module object).

The package is laid out by domain (docs/architecture.md); this path keeps working, with one
DeprecationWarning, and will be removed in a later version.
"""
import importlib
import sys
import warnings

if __name__ == "__main__":       # python -m exudyn_twt.model_checks
    import runpy
    warnings.warn("python -m exudyn_twt.model_checks is deprecated: python -m exudyn_twt.adapter.model_checks", DeprecationWarning, stacklevel=1)
    runpy.run_module("exudyn_twt.adapter.model_checks", run_name="__main__", alter_sys=True)
else:
    warnings.warn("exudyn_twt.model_checks is deprecated: import exudyn_twt.adapter.model_checks", DeprecationWarning, stacklevel=2)
    sys.modules[__name__] = importlib.import_module("exudyn_twt.adapter.model_checks")
