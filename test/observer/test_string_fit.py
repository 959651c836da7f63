"""The string's k, Jb and Cb from a measured bit speed (issue 14, part 1's optional item): k off Table 1 by
+20 % and Jb by -15 %, recovered from the exact simulator's bit speed with sensor noise, on the field scale
and on the lab rig's; the tool writes them into the params file, and says when it cannot."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from helpers import NOISE, env, stamps

from drillstring_observer.core.detection.detector import detect
from drillstring_observer.core.rig.calibration import fit_bit_rock
from drillstring_observer.core.rig.string_fit import BitRockLaw, fit_string
from drillstring_sim.core.params import DrillStringParams
from drillstring_sim.core.scenarios import LAB_RIG, Scenario, SensorNoise, simulate
from drillstring_sim.errors import ParameterError
from drillstring_sim.io.config import load_params

TABLE = DrillStringParams()
RIGS = {  # base parameters, drive voltage, WOB steps [kg], duration [s], rate [Hz], sensor noise
    "table": (TABLE, 125.0, (12000.0, 16000.0, 20000.0), 90.0, 100.0, NOISE),
    "lab-rig": (LAB_RIG, 20.0, (60.0, 70.0, 80.0), 30.0, 1000.0, SensorNoise(0.01, 0.01)),
}


def measured(rig: str, noisy: bool = True, seed: int = 7):
    """A run of the rig with k +20 % and Jb -15 %; bit speed (σ 0.01 rad/s) and TOB (σ 0.5 %) measured downhole."""
    base, volts, wobs, duration, rate, noise = RIGS[rig]
    true = base.replace(k=1.2 * base.k, Jb=0.85 * base.Jb)
    step = duration / len(wobs)
    sc = Scenario(
        duration=duration,
        voltage=((0.0, volts),),
        weight_on_bit=tuple((i * step, w) for i, w in enumerate(wobs)),
        parameters=true,
        seed=seed,
        **({"noise": noise} if noisy else {}),
    )
    tr = simulate(sc, rate=rate)
    rng = np.random.default_rng(seed)
    bit = tr.truth.bit_speed + (rng.normal(0.0, 0.01, tr.t.size) if noisy else 0.0)
    tob = tr.truth.tob + (rng.normal(0.0, 0.005 * np.mean(np.abs(tr.truth.tob)), tr.t.size) if noisy else 0.0)
    top = tr.surface_speed if noisy else tr.truth.top_speed
    return base, true, tr, bit, tob, top


@pytest.mark.parametrize("rig", list(RIGS))
def test_k_and_jb_within_5_percent_from_a_noisy_measured_bit_speed(rig):
    base, true, tr, bit, tob, top = measured(rig)
    det = detect(stamps(tr), bit, top)
    cal = fit_bit_rock(tr.t, bit, tob, tr.truth.wob, top, det.phases, np.median([c.period for c in det.cycles]), base)
    law = BitRockLaw(cal.mu_s, cal.mu_d, cal.cutting_torque, cal.ci["mu_s"], cal.ci["mu_d"])
    fit = fit_string(tr.t, bit, top, tr.truth.wob, det.phases, law, base)
    err = {n: getattr(fit, n) / getattr(true, n) - 1 for n in ("k", "Jb", "Cb")}
    assert abs(err["k"]) < 0.05 and abs(err["Jb"]) < 0.05, (err, fit)
    for n in ("k", "Jb", "Cb"):  # the truth lies in each 95 % interval (Cb's is the widest: see docs/calibration.md)
        assert abs(getattr(fit, n) - getattr(true, n)) <= fit.ci[n], (n, err, fit.ci_rel)
    assert fit.slips >= 20 and fit.ci_rel["k"] < 0.05 and fit.ci_rel["Cb"] > fit.ci_rel["k"]


def test_the_exact_model_is_recovered_exactly_without_noise():
    base, true, tr, bit, _, top = measured("table", noisy=False)
    law = BitRockLaw(true.mu_s, true.mu_d, true.cutting_torque)
    fit = fit_string(tr.t, bit, top, tr.truth.wob, detect(stamps(tr), bit, top).phases, law, base)
    assert abs(fit.k / true.k - 1) < 1e-3 and abs(fit.Jb / true.Jb - 1) < 1e-3 and abs(fit.Cb / true.Cb - 1) < 1e-2
    assert fit.residual_rel < 1e-3


def test_too_little_stick_slip_is_refused():
    base, true, tr, bit, _, top = measured("table", noisy=False)
    law = BitRockLaw(true.mu_s, true.mu_d, true.cutting_torque)
    with pytest.raises(ParameterError, match="at least 3 slides"):
        fit_string(tr.t, bit, top, tr.truth.wob, detect(stamps(tr), bit, top).phases[:2], law, base)
    with pytest.raises(ParameterError, match="mu_s - mu_d"):
        fit_string(
            tr.t, bit, top, tr.truth.wob, detect(stamps(tr), bit, top).phases, BitRockLaw(0.4, 0.4, 2600.0), base
        )


MAP = """time: {column: Time, unit: s}
signals:
  surface_speed: {column: SURF, unit: rad/s}
  bit_speed: {column: BIT, unit: rad/s}
  torque_on_bit: {column: TOB, unit: N.m}
  weight_on_bit: {column: WOB, unit: kg}
"""


def test_the_tool_writes_the_fitted_string_into_the_params_file(tmp_path):
    _, true, tr, bit, tob, top = measured("table")
    rows = np.column_stack([tr.t, top, bit, tob, tr.truth.wob])
    (tmp_path / "mwd.csv").write_text(
        "Time,SURF,BIT,TOB,WOB\n" + "\n".join(",".join(f"{v:.9g}" for v in r) for r in rows) + "\n"
    )
    (tmp_path / "map.yaml").write_text(MAP)
    out = tmp_path / "rig.yaml"
    cmd = [
        sys.executable,
        "-m",
        "drillstring_observer.cli.calibrate",
        str(tmp_path / "mwd.csv"),
        "--map",
        str(tmp_path / "map.yaml"),
        "--output",
        str(out),
    ]
    r = subprocess.run(cmd, capture_output=True, text=True, env=env(), timeout=600)
    assert r.returncode == 0, r.stderr
    fitted = load_params(out)
    assert abs(fitted.k / true.k - 1) < 0.05 and abs(fitted.Jb / true.Jb - 1) < 0.05, r.stdout
    text = out.read_text()
    assert "string from the measured bit speed" in text and "string from the measured bit speed" in r.stdout
    assert f"k {fitted.k:.5g} ± " in text
    assert "check: the fitted rig simulated" in r.stdout and "OUTSIDE" not in r.stdout, r.stdout  # issue 26


def test_without_a_measured_bit_speed_the_tool_says_what_it_cannot_fit(tmp_path):
    _, true, tr, _, _, top = measured("table")
    rows = np.column_stack([tr.t, top, tr.motor_current, tr.truth.voltage, tr.truth.wob])
    (tmp_path / "rig.csv").write_text(
        "Time,SURF,I,V,WOB\n" + "\n".join(",".join(f"{v:.9g}" for v in r) for r in rows) + "\n"
    )
    (tmp_path / "map.yaml").write_text(
        MAP.replace("bit_speed: {column: BIT, unit: rad/s}", "motor_current: {column: I, unit: A}").replace(
            "torque_on_bit: {column: TOB, unit: N.m}", "motor_voltage: {column: V, unit: V}"
        )
    )
    out = tmp_path / "rig.yaml"
    cmd = [
        sys.executable,
        "-m",
        "drillstring_observer.cli.calibrate",
        str(tmp_path / "rig.csv"),
        "--map",
        str(tmp_path / "map.yaml"),
        "--output",
        str(out),
    ]
    r = subprocess.run(cmd, capture_output=True, text=True, env=env(), timeout=600)
    assert r.returncode == 0, r.stderr
    assert "k, Jb, Cb not identified" in r.stdout and "no measured bit speed" in r.stdout
    assert load_params(out).k == TABLE.k and "k, Jb, Cb not identified" in out.read_text()
