"""Packaging (issue 8, item 4): the built wheel carries ``models/`` as
``exudyn_twt/models``, and the installed package finds its soils, vehicles and courses
from any folder (no source tree, no editable install).

``twt demo`` and ``twt run`` from the installed copy are not run here: a fresh install
compiles the numba kernels (about 55 s), beyond this test's budget; the installed copy
finds the same files through the same :func:`exudyn_twt.support._paths.models_dir`.
"""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

from exudyn_twt.support import _paths

ROOT = Path(__file__).resolve().parents[1]
SOURCES = ("exudyn_twt", "models", "setup.cfg", "pyproject.toml", "README.md", "MANIFEST.in")

CHECK = r"""
import json, sys
from pathlib import Path
import exudyn_twt
from exudyn_twt.support import _paths
from exudyn_twt.app import cli
from exudyn_twt.terramechanics import soils
from exudyn_twt.terramechanics.courses import from_csv
from exudyn_twt.vehicles.vehicle import load_vehicle
site = Path(sys.argv[1]).resolve()
res = {
    "package": str(Path(exudyn_twt.__file__).resolve()),
    "models": str(_paths.models_dir().resolve()),
    "lete_kphi": soils.get("LETE sand").kphi,
    "soils": soils.names(),
    "vehicle": load_vehicle("m1a1").name,
    "course_points": from_csv("profile4_like.csv").n_points,
    "help": cli.main(["run", "--help"]),
    "help_compare": cli.main(["compare", "--help"]),
    "help_dbp": cli.main(["dbp", "--help"]),
}
from exudyn_twt.studies import two_wheel                 # its rig data file, models/rigs/two_wheel.toml
from exudyn_twt.element.core import span                 # the element's parts (a sub-package)
res["rig_radius"] = two_wheel.RADIUS
res["core"] = str(Path(span.__file__).resolve())
print("RESULT " + json.dumps(res))
"""


def _copy_sources(dst: Path) -> None:
    for name in SOURCES:
        src = ROOT / name
        if src.is_dir():
            shutil.copytree(src, dst / name, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
        elif src.exists():
            shutil.copy2(src, dst / name)


def test_the_wheel_ships_the_models_and_the_installed_package_finds_them(tmp_path):
    src, dist, site, elsewhere = (tmp_path / n for n in ("src", "dist", "site", "elsewhere"))
    for d in (src, elsewhere):
        d.mkdir()
    _copy_sources(src)
    build = subprocess.run([sys.executable, "-m", "pip", "wheel", str(src), "--no-deps", "--no-build-isolation",
                            "-q", "-w", str(dist)], capture_output=True, text=True, timeout=300)
    assert build.returncode == 0, build.stdout + build.stderr
    (wheel,) = dist.glob("exudyn_twt-*.whl")
    with zipfile.ZipFile(wheel) as z:
        names = set(z.namelist())
        z.extractall(site)                     # a pure-Python wheel installs by unpacking
    shipped = {p.relative_to(ROOT / "models").as_posix() for p in (ROOT / "models").rglob("*")
               if p.is_file() and p.suffix in (".toml", ".csv", ".md")}
    assert shipped and {f"exudyn_twt/models/{n}" for n in shipped} <= names

    env = {k: v for k, v in os.environ.items() if k not in (_paths.ENV_VAR, "PYTHONPATH")}
    env["PYTHONPATH"] = str(site)
    p = subprocess.run([sys.executable, "-c", CHECK, str(site)], cwd=elsewhere, env=env, capture_output=True,
                       text=True, timeout=600)
    assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-3000:]
    res = json.loads(next(ln for ln in p.stdout.splitlines() if ln.startswith("RESULT "))[7:])
    assert res["package"].startswith(str(site.resolve()))          # the installed copy, not the clone
    assert res["models"] == str((site / "exudyn_twt" / "models").resolve())
    assert res["lete_kphi"] > 0 and "LETE sand" in res["soils"] and len(res["soils"]) >= 6
    assert res["vehicle"] == "M1A1" and res["course_points"] > 100
    assert res["help"] == 0 and "LETE sand" in p.stdout          # the --help lists the installed soils
    assert res["help_compare"] == 0 and res["help_dbp"] == 0
    assert res["rig_radius"] > 0 and res["core"].startswith(str(site.resolve()))


def test_models_dir_order(tmp_path, monkeypatch):
    monkeypatch.delenv(_paths.ENV_VAR, raising=False)
    here = Path(_paths.__file__).resolve().parent.parent   # the package folder
    installed = here / "models"
    expected = installed if installed.is_dir() else here.parent / "models"
    assert _paths.models_dir() == expected and (expected / "soils").is_dir()
    monkeypatch.setenv(_paths.ENV_VAR, str(tmp_path))
    assert _paths.models_dir() == tmp_path


def test_the_sdist_carries_the_models(tmp_path):
    import tarfile

    src = tmp_path / "src"
    src.mkdir()
    _copy_sources(src)
    p = subprocess.run([sys.executable, "-c", "import sys; from setuptools import build_meta as b; "
                        "print('SDIST', b.build_sdist(sys.argv[1]))", str(tmp_path / "sdist")],
                       cwd=src, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stdout + p.stderr
    name = next(ln for ln in p.stdout.splitlines() if ln.startswith("SDIST "))[6:]
    with tarfile.open(tmp_path / "sdist" / name) as t:
        members = {m.split("/", 1)[1] for m in t.getnames() if "/" in m}
    assert {"models/soils/lete_sand.toml", "models/vehicles/m1a1.toml", "models/courses/profile4_like.csv",
            "setup.cfg"} <= members
