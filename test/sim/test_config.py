from __future__ import annotations

import subprocess

import pytest
from helpers import env, tool

from drillstring_sim.errors import ConfigError
from drillstring_sim.io.config import load_params, load_scenario


def write(tmp_path, text, name="s.yaml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_scenario_file_of_the_issue(tmp_path):
    p = write(
        tmp_path,
        """
duration: 60.0
voltage: [[0.0, 125.0], [20.0, 200.0]]
weight_on_bit: [[0.0, 15000.0]]
parameters: {Ct: 63.54, Cb: 56.85}
noise: {surface_speed: 0.01, motor_current: 0.1}
seed: 1
""",
    )
    sc = load_scenario(str(p))
    assert sc.voltage == ((0.0, 125.0), (20.0, 200.0))
    assert sc.parameters.Ct == 63.54 and sc.noise.motor_current == 0.1


@pytest.mark.parametrize(
    "text,match",
    [
        ("duration: [1, 2\n", r"s\.yaml: line \d+ malformed YAML"),
        ("duraton: 5\n", r"unknown key 'duraton' \(did you mean 'duration'\?\)"),
        ("duration: fast\n", r"duration: expected a finite number, got 'fast'"),
        ("duration: -1\n", r"duration must be > 0"),
        ("voltage: [[0, 125], [20]]\n", r"voltage\[1\]: expected \[time, value\]"),
        ("parameters: {Jb: -3}\n", r"Jb must be > 0, got -3.0"),
        ("parameters: {Jbb: 3}\n", r"unknown key 'Jbb' \(did you mean 'Jb'\?\)"),
        ("weight_on_bit: [[0, 1e9]]\n", r"weight_on_bit value must be in"),
        ("noise: {surface_speed: -1}\n", r"noise surface_speed must be a number >= 0"),
    ],
)
def test_bad_scenario_files_give_one_clear_error(tmp_path, text, match):
    with pytest.raises(ConfigError, match=match):
        load_scenario(str(write(tmp_path, text)))


def test_unknown_preset():
    with pytest.raises(ConfigError, match="unknown scenario 'voltge-step'"):
        load_scenario("voltge-step")


def test_params_file_fields_and_geometry(tmp_path):
    assert load_params(str(write(tmp_path, "Jb: 150.0\n", "p.yaml"))).Jb == 150.0
    geo = load_params(
        str(
            write(
                tmp_path,
                "geometry: {Rp: 0.0635, rp: 0.0543, Lp: 1000, Rc: 0.1143, rc: 0.0286, Lc: 200, Rh: 0.155, eta: 0.02}\n",
                "g.yaml",
            )
        )
    )
    assert geo.k > 0 and geo.Jb > 0


def test_cli_error_is_one_line_exit_2(tmp_path):
    bad = write(tmp_path, "parameters: {mu_d: 0.9}\n")
    r = subprocess.run(
        [*tool("drillstring_sim"), "--scenario", str(bad), "--output", str(tmp_path / "o")],
        capture_output=True,
        text=True,
        env=env(),
    )
    assert r.returncode == 2
    assert r.stderr.count("\n") == 1 and "mu_d must be <= mu_s" in r.stderr and "Traceback" not in r.stderr


def test_every_parameter_has_its_unit_documented():
    from drillstring_sim.core.params import PARAM_UNITS, field_names
    from drillstring_sim.io.config import PARAMS_SPEC, SCENARIO_SPEC

    assert set(PARAM_UNITS) == set(field_names())
    assert {k.name for k in PARAMS_SPEC} == {*field_names(), "geometry"}
    assert all(k.doc for k in SCENARIO_SPEC)


@pytest.mark.parametrize("name,path", [("lab-rig", "config/lab_rig.yaml"), ("deep-well", "config/deep_well.yaml")])
def test_scale_presets_match_their_parameter_files(name, path):
    from helpers import ROOT

    from drillstring_sim.core.scenarios import preset

    assert load_params(ROOT / path) == preset(name).parameters
