"""Studies and rigs built on runs and the element: track-model comparison
(`compare`, `study`), drawbar pull (`dbp`, `drawbar`), parameter sweeps (`sweeps`), the
two-wheel study (`two_wheel`), the ANCF rig (`ancf_rig`) and the demo (`demo`).
"""
