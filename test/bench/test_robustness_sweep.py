"""bench/robustness.py's harness on one case per scale: the default analysis of a rig with every
torque scaled gives the same bit-speed error (the observer and the auto choice are scale-free)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "bench"))

import robustness


def test_scaled_rigs_give_the_same_bit_speed_error():
    sets = robustness.rig_sets()
    rows = []
    for name in ("x0.05", "x3"):
        tr = robustness.make_log(sets[name], 50.0, 1.0, 20.0)
        rows.append(robustness.one_row(name, sets[name], (50.0, 1.0, 20.0), "torque", tr))
    small, large = rows
    for est in ("auto", "rts", "filter"):
        assert small[est]["estimated"] and small[est]["finite"]
        assert small[est]["rms"][0] == pytest.approx(large[est]["rms"][0], rel=1e-3)
        assert large[est]["rms"][1] == pytest.approx(60.0 * small[est]["rms"][1], rel=1e-3)  # Tob error ×S: 3 / 0.05
    assert small["auto"]["share"] == large["auto"]["share"]
    assert not small["flags"] and small["detection"][1] > 0.5


def test_a_log_sampled_slower_than_the_rigs_fastest_oscillation_is_not_credible():
    """The stiff lab string (torsional mode 66 rad/s, a 0.095 s period) at 10 Hz: the samples alias
    the mode and the estimate was several rad/s off, which its innovations cannot show (the noise
    model's one-step prediction is as loose): since issue 25 the analysis refuses it up front, naming the
    period and the rate it needs; at 20 Hz (3.3 samples a period) it is estimated, good and credible."""
    rig = robustness.rig_sets()["stiff-lab"]
    verdicts = {}
    for rate in (10.0, 20.0):
        tr = robustness.make_log(rig, rate, 1.0, 30.0)
        row = robustness.one_row("stiff-lab", rig, (rate, 1.0, 30.0), "current", tr)
        verdicts[rate] = row["auto"]
    slow = verdicts[10.0]
    assert not slow["estimated"] and slow["credible"] is None
    assert "fastest oscillation (a period of 0.0947 s" in slow["reason"] and "more than 10.6 Hz" in slow["reason"]
    assert verdicts[20.0]["credible"] is True
