"""Subsystem builders: the template registry (exudyn_twt.vehicles.subsystems)."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from exudyn_twt.vehicles import subsystems, vehicle as vehicle_mod
from exudyn_twt.vehicles.subsystems import BUILDERS, RigidHull, builder_for, register_builder
from exudyn_twt.vehicles.vehicle import load_vehicle, vehicles_dir
from exudyn_twt.vehicles.vehicle_model import build_vehicle_model


def _file_with_hull_template(tmp_path, template: str):
    text = (vehicles_dir() / "m1a1.toml").read_text()
    assert text.count('template = "RigidHull"') == 1
    path = tmp_path / "custom.toml"
    path.write_text(text.replace('template = "RigidHull"', f'template = "{template}"'))
    return path


@pytest.fixture
def clean_registry(monkeypatch):
    """Undo any registration a test makes (builders and the templates a file may use)."""
    for kind in BUILDERS:
        monkeypatch.setitem(BUILDERS, kind, dict(BUILDERS[kind]))
    for kind in vehicle_mod.TEMPLATES:
        monkeypatch.setitem(vehicle_mod.TEMPLATES, kind, vehicle_mod.TEMPLATES[kind])


def test_every_shipped_template_has_a_builder():
    v = load_vehicle("m1a1")
    records = [("hull", v.hull), ("suspension", v.suspension), ("roadwheel", v.roadwheel), ("idler", v.idler),
               ("tensioner", v.idler.tensioner), ("sprocket", v.sprocket), ("track", v.track), ("drive", v.drive)]
    records += [("support_roller", r) for r in v.support_rollers]
    for kind, rec in records:
        assert isinstance(builder_for(kind, rec), subsystems.SubsystemBuilder)
    for kind, names in vehicle_mod.TEMPLATES.items():
        assert set(names) <= set(BUILDERS[kind]), kind


def test_unknown_template_in_a_vehicle_file_is_refused_naming_it(tmp_path):
    with pytest.raises(ValueError, match="hull.template = 'NoSuchHull'"):
        load_vehicle(_file_with_hull_template(tmp_path, "NoSuchHull"))


def test_template_without_builder_is_refused_before_building(clean_registry):
    v = load_vehicle("m1a1")
    ghost = dataclasses.replace(v, hull=dataclasses.replace(v.hull, template="GhostHull"))
    with pytest.raises(ValueError, match="hull template 'GhostHull' has no builder.*RigidHull"):
        build_vehicle_model(ghost, "flat")
    vehicle_mod.register_template("idler", "LooseIdler")        # a file may name it, but nothing builds it
    loose = dataclasses.replace(v, idler=dataclasses.replace(v.idler, template="LooseIdler"))
    with pytest.raises(ValueError, match="idler template 'LooseIdler' has no builder"):
        build_vehicle_model(loose, "flat")


def test_register_builder_checks_its_arguments(clean_registry):
    with pytest.raises(ValueError, match="unknown subsystem kind 'turret'"):
        register_builder("turret", "Turret", RigidHull)
    with pytest.raises(ValueError, match="must be a SubsystemBuilder subclass"):
        register_builder("hull", "NotABuilder", dict)


def test_registered_custom_builder_is_used(tmp_path, clean_registry):
    calls = []

    @register_builder("hull", "BallastedHull")
    class BallastedHull(RigidHull):
        """The rigid hull with 1000 kg of ballast at its CoM."""

        def build(self, ctx):
            calls.append(self.record.template)
            self.record = dataclasses.replace(self.record, mass=self.record.mass + 1000.0)
            super().build(ctx)

    v = load_vehicle(_file_with_hull_template(tmp_path, "BallastedHull"))
    assert v.hull.template == "BallastedHull"
    model = build_vehicle_model(v, "flat", settle_time=0.0)
    assert calls == ["BallastedHull"]
    hull_body = [b for b in range(model.mbs.systemData.NumberOfObjects())
                 if int(model.mbs.GetObject(b).get("nodeNumber", -1)) == int(model.nodes["hull"])]
    mass = model.mbs.GetObjectParameter(hull_body[0], "mass")
    assert mass == pytest.approx(v.hull.mass + 1000.0 + model.info["track_inertia_mass"], rel=1e-15)
    ref = build_vehicle_model("m1a1", "flat", settle_time=0.0)
    assert np.array_equal(model.wheel_states(), ref.wheel_states())    # same placement, only the hull differs
