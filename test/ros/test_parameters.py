"""The nodes' parameter tables: docs/nodes.md shows them exactly; they declare the
descriptors, refuse bad values at start (ConfigError: one line, exit 2) and on set
(a reason); the command line's ROS arguments are split by rcl."""

from __future__ import annotations

import inspect
import math
import subprocess
import sys
from pathlib import Path

import pytest
from rclpy.parameter import Parameter

from drillstring_observer.ros.observer_params import OBSERVER_PARAMS
from drillstring_sim.errors import ConfigError
from drillstring_sim.ros.simulator_params import SIMULATOR_PARAMS

pytestmark = pytest.mark.ros

ROOT = Path(__file__).resolve().parents[2]
TABLES = {"simulator": SIMULATOR_PARAMS, "observer": OBSERVER_PARAMS}


@pytest.mark.parametrize("table", TABLES.values(), ids=TABLES.keys())
def test_docs_show_the_table_exactly(table):
    text = table.markdown()
    assert text.startswith(f"<!-- params:{table.node_name} -->") and text.endswith("<!-- /params -->")
    assert text in (ROOT / "docs" / "nodes.md").read_text(), (
        f"docs/nodes.md's table of {table.node_name} differs from the code: run `python bench/docs.py`"
    )


def test_simulator_voltage_takes_the_scenarios_range():
    from drillstring_sim.core.scenarios import MAX_VOLTAGE

    assert SIMULATOR_PARAMS["motor_voltage"].range == (-MAX_VOLTAGE, MAX_VOLTAGE) == (-1000.0, 1000.0)
    assert SIMULATOR_PARAMS["motor_voltage"].default_doc == "scenario's"


@pytest.mark.parametrize("node", ["simulator", "observer"])
def test_constructor_defaults_are_the_tables(node):
    from drillstring_observer.ros.observer_node import ObserverNode
    from drillstring_sim.ros.simulator_node import SimulatorNode

    cls, table = (SimulatorNode, SIMULATOR_PARAMS) if node == "simulator" else (ObserverNode, OBSERVER_PARAMS)
    names = {"params_file": "params_file"}
    for name, p in inspect.signature(cls.__init__).parameters.items():
        if names.get(name, name) in table.specs:
            assert p.default == table.default(name), name


def make_sim(ctx, **over):
    from drillstring_sim.ros.simulator_node import SimulatorNode

    return SimulatorNode(
        "voltage-step", context=ctx, parameter_overrides=[Parameter(k, value=v) for k, v in over.items()]
    )


def make_obs(ctx, **over):
    from drillstring_observer.ros.observer_node import ObserverNode

    return ObserverNode(context=ctx, parameter_overrides=[Parameter(k, value=v) for k, v in over.items()])


@pytest.mark.parametrize(
    ("make", "over", "match"),
    [
        (make_sim, {"motor_voltage": 5000.0}, r"motor_voltage.*range"),
        (make_sim, {"motor_voltage": math.nan}, r"motor_voltage.*(range|must be in).*nan"),
        (make_sim, {"scenario": 3}, r"scenario: expected a str"),
        (make_sim, {"publish_rate": 0.5}, r"publish_rate.*range"),
        (make_sim, {"seed": -1}, r"seed.*range"),
        (make_obs, {"window": -3.0}, r"window.*range"),
        (make_obs, {"speed_std": math.inf}, r"speed_std.*(range|must be in).*inf"),
        (make_obs, {"reliable_input": "yes"}, r"reliable_input: expected a bool"),
    ],
    ids=[
        "sim-voltage-range",
        "sim-voltage-nan",
        "sim-scenario-int",
        "sim-rate",
        "sim-seed",
        "obs-window",
        "obs-inf",
        "obs-type",
    ],
)
def test_bad_value_at_start_is_a_config_error(ctx, make, over, match):
    with pytest.raises(ConfigError, match=match):
        make(ctx, **over)


def test_descriptors_carry_ranges_and_read_only(ctx):
    sim = make_sim(ctx, motor_voltage=-200.0)  # the scenarios' range: a negative voltage is accepted
    try:
        assert sim.sim.voltage == -200.0
        d = sim.describe_parameter("motor_voltage")
        assert (d.floating_point_range[0].from_value, d.floating_point_range[0].to_value) == (-1000.0, 1000.0)
        assert d.description == (
            "DC drive armature voltage (a set overrides the scenario's schedule from then on; the scenarios' range) [V]"
        )
        assert sim.describe_parameter("seed").integer_range[0].to_value == 2**31 - 1
        assert sim.describe_parameter("publish_rate").read_only and not d.read_only
        assert {n for n in SIMULATOR_PARAMS.specs if sim.has_parameter(n)} == set(SIMULATOR_PARAMS.specs)
    finally:
        sim.destroy_node()


def test_sets_are_validated_with_a_reason(ctx):
    sim, obs = make_sim(ctx), make_obs(ctx)
    try:
        res = sim.set_parameters([Parameter("motor_voltage", value=-1500.0)])[0]
        assert (
            not res.successful and "motor_voltage" in res.reason and "-1500.0" in res.reason
        )  # rclpy's descriptor check or ours
        assert (
            sim.set_parameters([Parameter("motor_voltage", value=-100.0)])[0].successful and sim.sim.voltage == -100.0
        )
        res = sim.set_parameters([Parameter("seed", value=3)])[0]
        assert not res.successful and "read-only" in res.reason
        res = sim.set_parameters([Parameter("weight_on_bit", value=0.0)])[0]
        assert res.successful == (sum(abs(h.amplitude) for h in sim.scenario.wob_perturbation) == 0)
        res = obs.set_parameters([Parameter("dwell", value=math.nan)])[0]
        assert not res.successful and "dwell" in res.reason
        res = obs.set_parameters([Parameter("power_topic", value="/x")])[0]
        assert not res.successful and "read-only" in res.reason
        assert obs.set_parameters([Parameter("dwell", value=1.0)])[0].successful
    finally:
        sim.destroy_node()
        obs.destroy_node()


def test_table_validate_without_a_node():
    ok = SIMULATOR_PARAMS.validate([Parameter("duration", value=5.0), Parameter("use_sim_time", value=True)])
    assert ok.successful
    bad = SIMULATOR_PARAMS.validate([Parameter("duration", value=-1.0)])
    assert not bad.successful and bad.reason == "duration must be in [0.0, 10000000.0], got -1.0"
    assert not OBSERVER_PARAMS.validate([Parameter("window", value=True)]).successful  # a bool is not a number


def test_split_ros_args():
    from drillstring_sim.ros.process import split_ros_args

    own, full = split_ros_args("prog", ["--x", "1", "--ros-args", "-p", "a:=1", "--", "--y"])
    assert own == ["--x", "1", "--y"] and full == ["prog", "--x", "1", "--ros-args", "-p", "a:=1", "--", "--y"]
    assert split_ros_args("prog", ["--x"]) == (["--x"], ["prog", "--x"])
    with pytest.raises(ConfigError, match="bad ROS arguments"):
        split_ros_args("prog", ["--ros-args", "-p", "bad"])


def test_offline_simulator_does_not_import_rclpy(tmp_path):
    code = (
        "import sys\nfrom drillstring_sim.cli.sim import main\n"
        f"assert main(['--duration', '0.5', '--output', {str(tmp_path / 'bag')!r}]) == 0\n"
        "assert 'rclpy' not in sys.modules, 'rclpy imported offline'\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=600)
    assert r.returncode == 0, r.stderr


@pytest.mark.parametrize(
    "prog",
    ["drillstring_sim", "drillstring_observer", "drillstring_record", "drillstring_replay", "drillstring_monitor"],
)
def test_bad_ros_arguments_are_one_line(prog, tmp_path):
    from helpers import env, tool

    extra = {
        "drillstring_replay": [str(tmp_path)],
        "drillstring_monitor": ["run"],
        "drillstring_record": ["-o", str(tmp_path / "b")],
    }
    r = subprocess.run(
        [*tool(prog), *extra.get(prog, []), "--ros-args", "-p", "bad"],
        capture_output=True,
        text=True,
        env=env(),
        timeout=600,
    )
    assert r.returncode == 2 and "Traceback" not in r.stderr and r.stderr.count("\n") == 1, r.stderr
    assert r.stderr.startswith(f"{prog}: error: bad ROS arguments"), r.stderr


def test_integers_are_taken_for_doubles(ctx):
    sim = make_sim(ctx, motor_voltage=250, duration=5)  # -p motor_voltage:=250 gives an integer
    try:
        assert sim.get_parameter("motor_voltage").type_ == Parameter.Type.DOUBLE and sim.sim.voltage == 250.0
        assert sim.duration == 5.0
        res = sim.set_parameters([Parameter("motor_voltage", value=300)])[0]  # ros2 param set ... 300
        assert res.successful, res.reason
        assert sim.sim.voltage == 300.0 and isinstance(sim.get_parameter("motor_voltage").value, float)
        res = sim.set_parameters([Parameter("motor_voltage", value=5000)])[0]  # the range still holds
        assert not res.successful and "motor_voltage" in res.reason
        res = sim.set_parameters([Parameter("motor_voltage", value="250")])[0]  # and the type check for the rest
        assert not res.successful
    finally:
        sim.destroy_node()


@pytest.mark.parametrize(
    ("make", "name", "hint"),
    [
        (make_obs, "desing", "did you mean 'design'?"),
        (make_sim, "motor_votage", "did you mean 'motor_voltage'?"),
        (make_obs, "zzz", "known: design, poles"),
    ],
)
def test_unknown_overrides_are_refused(ctx, make, name, hint):
    with pytest.raises(ConfigError, match=f"unknown parameter '{name}'") as err:
        make(ctx, **{name: "kalman"})
    assert hint in str(err.value)


def _params_file(path: Path, body: str) -> Path:
    path.write_text("/**:\n  ros__parameters:\n" + "".join(f"    {line}\n" for line in body.splitlines()))
    return path


@pytest.mark.parametrize(
    ("name", "body", "expect"),
    [
        (
            "typo.yaml",
            "desing: poles",
            "unknown parameter 'desing' of drillstring_observer (from -p or --params-file) (did you mean 'design'?)",
        ),
        ("missing.yaml", None, "--params-file {path}: no such file"),
    ],
    ids=["unknown-key", "missing-file"],
)
def test_params_file_errors_are_one_line(tmp_path, name, body, expect):
    from helpers import env, tool

    path = tmp_path / name if body is None else _params_file(tmp_path / name, body)
    r = subprocess.run(
        [*tool("drillstring_observer"), "--ros-args", "--params-file", str(path)],
        capture_output=True,
        text=True,
        env=env(),
        timeout=600,
    )
    assert r.returncode == 2 and "Traceback" not in r.stderr and r.stderr.count("\n") == 1, r.stderr
    assert r.stderr == f"drillstring_observer: error: {expect.format(path=path)}\n"


def test_shipped_params_files_hold_only_known_keys():
    import yaml

    for name, table in (("observer.yaml", OBSERVER_PARAMS), ("simulator.yaml", SIMULATOR_PARAMS)):
        keys = yaml.safe_load((ROOT / "config" / name).read_text())["/**"]["ros__parameters"]
        assert set(keys) - {"use_sim_time"} <= set(table.specs), (name, set(keys) - set(table.specs))
