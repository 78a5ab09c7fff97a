"""The track-wheel-terrain super-element (Ma & Perkins 2005): track and wheel
records, the ground segment (`segment`, its parts in `core`), the free span, the closed
track loop, the mesh and geometry, the compiled kernels (`_fast`, `_kernels`, their compile
plan and `precompile`) and the static settling. Nothing here imports Exudyn; the element
depends only on `exudyn_twt.terramechanics` and `exudyn_twt.support`.
"""
