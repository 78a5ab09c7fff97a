"""The Exudyn side: the element as an Exudyn object (`exudyn`: handle, history,
hooks), its drawing (`graphics`), its sensors and replay (`sensors`) and the model checks
(`model_checks`).
Depends on `exudyn_twt.element` and `exudyn_twt.terramechanics`.
"""
