"""The Kalman tuning's defaults follow the rig (issue 17): Table 1's values on Table 1's rig,
scaled elsewhere, and an explicit value always wins."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from drillstring_observer.core.estimation.design import design_observer
from drillstring_observer.core.estimation.gains import TABLE1_TUNING, KalmanTuning, rig_tuning
from drillstring_observer.core.live.config import KALMAN_PARAMS
from drillstring_observer.errors import ObserverDesignError
from drillstring_observer.ros.observer_params import OBSERVER_PARAMS
from drillstring_sim.core.params import DrillStringParams
from drillstring_sim.core.scenarios import DEEP_WELL, LAB_RIG


@pytest.mark.parametrize("params", [DrillStringParams(), DEEP_WELL], ids=["table1", "deep-well"])
def test_defaults_on_rigs_with_table1_torque_scale_are_table1_values_exactly(params):
    assert rig_tuning(params) == TABLE1_TUNING  # exact, not approximate: their outputs are unchanged
    assert design_observer(params, "kalman", variant="torque").tuning == KalmanTuning(**TABLE1_TUNING)


def test_lab_rig_defaults_scale_with_its_torque_scale():
    t = rig_tuning(LAB_RIG)
    ratio = max(LAB_RIG.cutting_torque, LAB_RIG.k, 1.0) / max(
        DrillStringParams().cutting_torque, DrillStringParams().k, 1.0
    )
    assert ratio == pytest.approx(10.0 / 2600.0)
    assert t["torque_std"] == pytest.approx(15.0 * ratio, rel=1e-12)
    assert t["tob_walk"] == pytest.approx(1e7 * ratio**2, rel=1e-12)
    assert (t["speed_std"], t["current_std"]) == (0.03, 0.3)  # the sensors', not the rig's


def test_explicit_value_wins_and_none_is_filled():
    tun = KalmanTuning(tob_walk=5.0).for_rig(LAB_RIG)
    assert tun.tob_walk == 5.0 and tun.torque_std == pytest.approx(rig_tuning(LAB_RIG)["torque_std"])
    assert design_observer(LAB_RIG, "kalman", tuning=KalmanTuning(tob_walk=5.0)).tuning.tob_walk == 5.0


def test_node_default_zero_builds_the_cli_design():
    # the node maps 0 to None (the rig's default); the CLI's AnalysisConfig holds KalmanTuning()
    node = KalmanTuning(**{n: float(OBSERVER_PARAMS.default(n)) or None for n in KALMAN_PARAMS})
    a = design_observer(LAB_RIG, "kalman", variant="current", tuning=node)
    b = design_observer(LAB_RIG, "kalman", variant="current", tuning=KalmanTuning())
    assert a is b  # the same memoised design
    assert np.array_equal(a.discrete(0.01).F, b.discrete(0.01).F)


def test_bad_explicit_value_is_refused():
    with pytest.raises(ObserverDesignError, match="tob_walk must be > 0"):
        dataclasses.replace(KalmanTuning(), tob_walk=-1.0)
