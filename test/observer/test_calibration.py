"""Fitting the rig's bit-rock law (issue 14, part 1): μs and μd off Table 2, WOB in steps."""

from __future__ import annotations

import subprocess

import numpy as np
import pytest
from helpers import NOISE, env, stamps, tool

from drillstring_observer.core.detection.detector import detect
from drillstring_observer.core.rig.calibration import fit_bit_rock
from drillstring_sim.core.params import DrillStringParams
from drillstring_sim.core.scenarios import Scenario, simulate
from drillstring_sim.io.config import load_params
from drillstring_sim.io.sim_bag import write_trajectory

TABLE = DrillStringParams()


def run(mu_s, mu_d, wobs, volts=125.0, noise=None, duration=90.0, rate=100.0, params=TABLE):
    step = duration / len(wobs)
    sc = Scenario(
        name="cal",
        duration=duration,
        voltage=((0.0, volts),),
        weight_on_bit=tuple((i * step, w) for i, w in enumerate(wobs)),
        parameters=params.replace(mu_s=mu_s, mu_d=mu_d),
        **({"noise": noise} if noise else {}),
    )
    return simulate(sc, rate=rate)


@pytest.mark.parametrize(
    "mu_s,mu_d,volts,wobs",
    [(0.78, 0.32, 125.0, (12000.0, 16000.0, 20000.0)), (0.45, 0.36, 90.0, (15000.0, 20000.0, 25000.0))],
)
def test_recovered_within_5_percent_from_the_measured_signals(mu_s, mu_d, volts, wobs):
    tr = run(mu_s, mu_d, wobs, volts)
    res = detect(stamps(tr), tr.truth.bit_speed, tr.surface_speed)
    period = np.median([c.period for c in res.cycles])
    cal = fit_bit_rock(
        tr.t, tr.truth.bit_speed, tr.truth.tob, tr.truth.wob, tr.surface_speed, res.phases, period, TABLE
    )
    assert abs(cal.mu_s / mu_s - 1) < 0.05 and abs(cal.mu_d / mu_d - 1) < 0.05, cal
    assert abs(cal.cutting_torque / TABLE.cutting_torque - 1) < 0.05 and not cal.notes


def test_one_wob_level_says_what_cannot_be_separated():
    tr = run(0.7, 0.45, (15000.0,))
    res = detect(stamps(tr), tr.truth.bit_speed, tr.surface_speed)
    cal = fit_bit_rock(
        tr.t,
        tr.truth.bit_speed,
        tr.truth.tob,
        tr.truth.wob,
        tr.surface_speed,
        res.phases,
        np.median([c.period for c in res.cycles]),
        TABLE,
    )
    assert cal.notes and "cannot be told apart" in cal.notes[0] and cal.cutting_torque == TABLE.cutting_torque
    assert abs(cal.mu_s / 0.7 - 1) < 0.05 and abs(cal.mu_d / 0.45 - 1) < 0.05


def test_lab_rig_magnitudes_fit_as_well():
    from drillstring_sim.core.scenarios import LAB_RIG

    tr = run(0.7, 0.4, (50.0, 60.0, 70.0), volts=20.0, duration=30.0, rate=1000.0, params=LAB_RIG)
    res = detect(stamps(tr), tr.truth.bit_speed, tr.surface_speed)
    cal = fit_bit_rock(
        tr.t,
        tr.truth.bit_speed,
        tr.truth.tob,
        tr.truth.wob,
        tr.surface_speed,
        res.phases,
        np.median([c.period for c in res.cycles]),
        LAB_RIG,
    )
    assert abs(cal.mu_s / 0.7 - 1) < 0.05 and abs(cal.mu_d / 0.4 - 1) < 0.05, cal


def test_the_tool_fits_from_the_observer_within_10_percent_and_writes_a_params_file(tmp_path):
    bag = tmp_path / "cal"
    write_trajectory(run(0.72, 0.52, (15000.0, 20000.0, 25000.0), noise=NOISE), bag)
    out = tmp_path / "fit" / "rig.yaml"
    r = subprocess.run(
        [*tool("drillstring_calibrate"), str(bag), "--output", str(out)],
        capture_output=True,
        text=True,
        env=env(),
        timeout=600,
    )
    assert r.returncode == 0, r.stderr
    fitted = load_params(out)  # every tool takes it through --params
    assert abs(fitted.mu_s / 0.72 - 1) < 0.10 and abs(fitted.mu_d / 0.52 - 1) < 0.10, r.stdout
    assert "±" in out.read_text() and "residual RMS" in out.read_text()
    assert (out.parent / "calibration.png").stat().st_size > 10_000
