"""Property-based tests: any finite input gives finite output or a clear error."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from drillstring_observer.core.detection.detector import StreamingDetector
from drillstring_observer.core.estimation.design import design_observer
from drillstring_observer.core.estimation.observer import StreamingObserver
from drillstring_observer.io.logs.reader import parse_map
from drillstring_sim.core.params import DrillStringParams
from drillstring_sim.errors import ConfigError, DrillstringError
from drillstring_sim.io.config import load_scenario

P = DrillStringParams()
DESIGNS = {name: design_observer(P, name) for name in ("kalman", "poles")}
finite = st.floats(allow_nan=False, allow_infinity=False, width=64)
anyfloat = st.floats(allow_nan=True, allow_infinity=True, width=64)
sample = st.tuples(st.integers(-2_000_000_000, 3_000_000_000), anyfloat, anyfloat, anyfloat)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(design=st.sampled_from(sorted(DESIGNS)), samples=st.lists(sample, min_size=1, max_size=60))
def test_observer_step_never_raises_and_never_emits_nonfinite(design, samples):
    obs = StreamingObserver(DESIGNS[design], P)
    det = StreamingDetector()
    t = 0
    for dt, u, speed, current in samples:
        t += dt
        z = obs.step(t, u, [speed, current])
        if z is not None:
            assert np.all(np.isfinite(z))
            det.step(t, float(z[2]), speed)
    assert obs.accepted + sum(obs.skipped.values()) == len(samples)


@settings(max_examples=80, deadline=None)
@given(
    samples=st.lists(
        st.tuples(st.integers(1_000, 50_000_000), st.floats(-50, 50), st.floats(-100, 100), st.floats(0, 5000)),
        min_size=2,
        max_size=80,
    )
)
def test_plausible_samples_are_all_used(samples):
    obs = StreamingObserver(DESIGNS["kalman"], P)
    t = 0
    for dt, speed, current, volt in samples:
        t += dt
        assert obs.step(t, volt, [speed, current]) is not None


yaml_leaf = st.one_of(st.none(), st.booleans(), st.integers(-(10**6), 10**6), anyfloat, st.text(max_size=12))
yaml_value = st.recursive(
    yaml_leaf,
    lambda kids: st.one_of(st.lists(kids, max_size=4), st.dictionaries(st.text(max_size=10), kids, max_size=4)),
    max_leaves=12,
)
signal_spec = st.dictionaries(
    st.sampled_from(["topic", "field", "scale", "offset", "null", "junk"]), yaml_value, max_size=5
)
field_map = st.fixed_dictionaries(
    {
        "signals": st.one_of(
            yaml_value,
            st.dictionaries(
                st.sampled_from(["surface_speed", "surface_torque", "motor_current", "bit_speed", "speed"]),
                signal_spec,
                max_size=4,
            ),
        )
    },
    optional={"time": st.one_of(st.sampled_from(["header", "log"]), yaml_value)},
)


@settings(max_examples=300, deadline=None)
@given(data=st.one_of(field_map, yaml_value))
def test_field_map_parser_gives_a_map_or_a_clear_error(data):
    try:
        fmap = parse_map(data, "map.yaml")
    except ConfigError as err:
        assert str(err).startswith("map.yaml") and "\n" not in str(err)
        return
    for spec in fmap.signals.values():
        assert spec.topic.startswith("/") and math.isfinite(spec.scale) and spec.scale != 0
        spec.path()


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    data=st.dictionaries(
        st.sampled_from(
            ["duration", "voltage", "weight_on_bit", "parameters", "noise", "seed", "wob_perturbation", "x"]
        ),
        yaml_value,
        max_size=5,
    )
)
def test_scenario_files_give_a_scenario_or_a_clear_error(tmp_path, data):
    p = tmp_path / "s.yaml"
    p.write_text(yaml.safe_dump(data))
    try:
        sc = load_scenario(str(p))
    except DrillstringError as err:
        assert "\n" not in str(err)
        return
    assert sc.duration > 0


def test_known_bad_map_is_clear():
    with pytest.raises(ConfigError, match="signals needs surface_speed"):
        parse_map({"signals": {"motor_current": {"topic": "/a", "field": "current"}}}, "map.yaml")
