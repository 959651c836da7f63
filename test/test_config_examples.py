"""Every file in config/ loads with the project's own loaders (so the documented examples stay
valid), the field maps read their sample logs, and every example is documented (comments)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from drillstring_sim.core.params import DrillStringParams, Geometry, from_geometry
from drillstring_sim.io.config import load_params, load_scenario
from drillstring_sim.io.yaml_spec import number

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "config"
FILES = sorted(p.name for p in CONFIG.iterdir() if p.is_file())

PARAMS = ("rig_parameters.yaml", "rig_geometry.yaml", "lab_rig.yaml", "deep_well.yaml", "tapered_string.yaml")
MAPS = {
    "map_bag.yaml": "bags/field_hf.bag",
    "map_csv.yaml": "bags/rig_export.csv",
    "map_witsml.yaml": "bags/rig_export_witsml",
    "map_las.yaml": "bags/rig_export.las",
}
ROS = {
    "observer.yaml": "drillstring_observer.ros.observer_params:OBSERVER_PARAMS",
    "simulator.yaml": "drillstring_sim.ros.simulator_params:SIMULATOR_PARAMS",
}
OTHER = ("scenario.yaml", "foxglove_layout.json")


def test_every_file_has_a_loader_here():
    known = {*PARAMS, *MAPS, *ROS, *OTHER}
    assert set(FILES) <= known, f"config/ files without a check in this test: {sorted(set(FILES) - known)}"
    assert {"rig_parameters.yaml", "rig_geometry.yaml", "scenario.yaml", *MAPS} <= set(FILES)


@pytest.mark.parametrize("name", [f for f in FILES if f.endswith(".yaml")])
def test_documented(name):
    lines = (CONFIG / name).read_text().splitlines()
    assert lines[0].startswith("#"), f"{name}: starts without a comment saying what it is and how it is used"
    keyed = [ln for ln in lines if ":" in ln and not ln.lstrip().startswith("#") and not ln.rstrip().endswith(":")]
    if name in (*PARAMS, "scenario.yaml"):  # a key, its unit and range on its line (a map's keys: in its header block)
        assert all("#" in ln for ln in keyed if not ln.lstrip().startswith("-")), (
            f"{name}: keys without a comment: {[ln for ln in keyed if '#' not in ln]}"
        )


@pytest.mark.parametrize("name", PARAMS)
def test_rig_parameters(name):
    p = load_params(CONFIG / name)
    assert isinstance(p, DrillStringParams)
    if name == "rig_parameters.yaml":  # every field, at Tables 1-2
        data = yaml.safe_load((CONFIG / name).read_text())
        assert set(data) == set(DrillStringParams().as_dict()) and p == DrillStringParams()
    if name == "rig_geometry.yaml":
        data = yaml.safe_load((CONFIG / name).read_text())
        assert set(data["geometry"]) == set(Geometry.__dataclass_fields__)
        assert p == from_geometry(Geometry(**data["geometry"]))  # the other fields as Tables 1-2


def test_scenario_has_every_key():
    from drillstring_sim.io.config import SCENARIO_SPEC

    data = yaml.safe_load((CONFIG / "scenario.yaml").read_text())
    assert set(data) == {k.name for k in SCENARIO_SPEC}
    sc = load_scenario(str(CONFIG / "scenario.yaml"))
    assert (
        sc.name == "my-step"
        and sc.voltage[1] == (20.0, 200.0)
        and len(sc.wob_perturbation) == 2
        and sc.noise.motor_current == 0.1
    )


@pytest.mark.parametrize("name", sorted(MAPS))
def test_field_map_reads_its_sample(name):
    from drillstring_observer.io.logs.reader import load_map, read_signals

    fmap = load_map(str(CONFIG / name))
    sig, _ = read_signals(ROOT / MAPS[name], fmap)
    assert sig.t.size > 1000
    speed = sig.surface_speed[np.isfinite(sig.surface_speed)]
    assert 1.0 < np.median(speed) < 15.0  # rad/s: the units were converted (in rpm the median is ~10x larger)


@pytest.mark.parametrize("name", sorted(ROS))
def test_ros_parameter_file(name):
    """Every key a parameter of the node's own table, with a value of its type and in its range."""
    import importlib

    module, attr = ROS[name].split(":")
    table = getattr(importlib.import_module(module), attr)
    data = yaml.safe_load((CONFIG / name).read_text())
    params = data["/**"]["ros__parameters"]
    for key, value in params.items():
        if key == "use_sim_time":
            continue
        assert key in table.specs, f"{name}: {key} is not a parameter of {table.node_name}"
        spec = table[key]
        if (
            spec.type is float
        ):  # rcl reads 1.0e7 as a double, PyYAML as a string: the project's number reader takes both
            value = number(f"{name}: {key}", value)
        assert isinstance(value, spec.type) and not (spec.type is not bool and isinstance(value, bool)), (key, value)
        assert spec.problem(value) is None, spec.problem(value)
    if name == "simulator.yaml":
        load_scenario(params["scenario"])


def test_foxglove_layout_is_json():
    assert json.loads((CONFIG / "foxglove_layout.json").read_text())
