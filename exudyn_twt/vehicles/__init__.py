"""Vehicles: the description read from a vehicle file (`vehicle`: records,
templates, reader), one builder per template (`subsystems`) and the assembled Exudyn model
(`vehicle_model`).
"""
