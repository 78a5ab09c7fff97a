"""Soil and ground: the soil laws and their registry (`soils`), the
unload/reload memory (`soil_memory`), the terrain profile (`terrain`), the shipped courses
(`courses`) and the closed forms of terramechanics (`closed_forms`). No Exudyn import; it
depends only on `exudyn_twt.support`.
"""
