"""A fitted rig you can trust (issue 26), on the cases that broke it: lab-scale logs with the WOB varying
±15 % cycle to cycle (lab_logs.py), a true cutting torque of zero (an unbounded fit goes negative) and a
small positive one, a log too short to identify the string, a lab log without a base rig; the file holds
what the tool prints, and the fitted rig simulated at the log's operating point matches the log."""

from __future__ import annotations

import math
import re
import subprocess

import numpy as np
import pytest
from helpers import env, stamps, tool
from lab_logs import lab_log, lab_truth

from drillstring_observer.core.detection.detector import detect
from drillstring_observer.core.rig.calibration import CalibrationConfig, breakaway_points, fit_bit_rock, sliding_points
from drillstring_observer.core.rig.string_fit import BitRockLaw, fit_string
from drillstring_sim.core.bit_rock import breakaway_torque, slip_torque
from drillstring_sim.core.scenarios import LAB_RIG
from drillstring_sim.io.config import load_params

G_R = 0.5 * LAB_RIG.g * LAB_RIG.Rbit


def law(tc: float, seed: int = 5):
    truth = lab_truth(tc)
    tr, bit, tob, top = lab_log(truth, seed=seed)
    det = detect(stamps(tr), bit, top)
    period = float(np.median([c.period for c in det.cycles]))
    cal = fit_bit_rock(tr.t, bit, tob, tr.truth.wob, top, det.phases, period, LAB_RIG)
    return truth, (tr, bit, tob, top, det, period), cal


def unbounded_cutting_torque(tr, bit, tob, top, det, period) -> float:
    """The fit as it was before issue 26: one unbounded least squares over every breakaway and sliding sample."""
    wb, yb = breakaway_points(tr.t, tob, tr.truth.wob, det.phases)
    wsl, ysl = sliding_points(tr.t, bit, tob, tr.truth.wob, top, det.phases, period, CalibrationConfig())
    X = np.zeros((wb.size + wsl.size, 3))
    X[:, 0], X[: wb.size, 2], X[wb.size :, 1] = 1.0, wb, wsl
    sw = np.sqrt(np.concatenate([np.full(wb.size, 1.0 / wb.size), np.full(wsl.size, 1.0 / wsl.size)]))
    return float(np.linalg.lstsq(X * sw[:, None], np.concatenate([yb, ysl]) * sw, rcond=None)[0][0])


def test_a_zero_cutting_torque_is_fitted_at_its_bound_where_the_unbounded_fit_goes_negative():
    truth, log, cal = law(0.0)
    assert unbounded_cutting_torque(*log) < 0.0  # the case of the real lab log: -0.71 N·m there
    assert 0.0 <= cal.cutting_torque <= cal.ci["cutting_torque"] and cal.mu_d <= cal.mu_s and not cal.held
    w = cal.mean_wob
    assert abs(cal.slip_torque(G_R) / slip_torque(truth, w) - 1) < 0.02, cal
    assert abs(cal.breakaway_torque(G_R) / breakaway_torque(truth, w) - 1) < 0.02, cal
    assert cal.params(LAB_RIG).cutting_torque == pytest.approx(cal.cutting_torque, abs=1e-12)  # no clipping


def test_a_small_positive_cutting_torque_lies_in_its_interval():
    truth, _, cal = law(0.3)
    assert abs(cal.cutting_torque - 0.3) <= cal.ci["cutting_torque"], cal
    assert abs(cal.mu_s / truth.mu_s - 1) < 0.02 and abs(cal.mu_d / truth.mu_d - 1) < 0.02, cal


def test_the_string_on_the_varying_wob_log_and_its_half_period():
    truth, (tr, bit, _, top, det, _), cal = law(0.3)
    fit = fit_string(
        tr.t, bit, top, tr.truth.wob, det.phases, BitRockLaw(cal.mu_s, cal.mu_d, cal.cutting_torque, 0.0, 0.0), LAB_RIG
    )
    assert abs(fit.k / truth.k - 1) < 0.05 and abs(fit.Jb / truth.Jb - 1) < 0.05, fit
    hp = math.pi * math.sqrt(truth.Jb / truth.k)
    assert abs(fit.half_period[0] - hp) <= fit.half_period[1] < 0.02 * hp, fit.half_period
    assert fit.verdicts["Cb"].identified or "Cb" in fit.held  # a value either identified or the base's
    assert any({a, b} == {"Jb", "k"} for a, b, _ in fit.correlated)  # reported as a pair


MAP = """time: {column: Time, unit: s}
signals:
  surface_speed: {column: SURF, unit: rad/s}
  bit_speed: {column: BIT, unit: rad/s}
  torque_on_bit: {column: TOB, unit: N.m}
  weight_on_bit: {column: WOB, unit: N}
"""


def write_log(folder, tc: float, duration: float, seed: int = 5):
    tr, bit, tob, top = lab_log(lab_truth(tc), duration=duration, seed=seed)
    rows = np.column_stack([tr.t, top, bit, tob, tr.truth.wob * LAB_RIG.g])
    (folder / "lab.csv").write_text(
        "Time,SURF,BIT,TOB,WOB\n" + "\n".join(",".join(f"{v:.9g}" for v in r) for r in rows) + "\n"
    )
    (folder / "map.yaml").write_text(MAP)
    return folder / "lab.csv", folder / "map.yaml"


def calibrate(log, mapping, out, *extra):
    cmd = [*tool("drillstring_calibrate"), str(log), "--map", str(mapping), "--output", str(out), "--force", *extra]
    return subprocess.run(cmd, capture_output=True, text=True, env=env(), timeout=600)


@pytest.fixture(scope="module")
def lab_csv(tmp_path_factory):
    return write_log(tmp_path_factory.mktemp("lab"), 0.0, 30.0)


def test_the_file_holds_what_the_tool_prints_and_the_fitted_rig_matches_the_log(lab_csv, tmp_path):
    out = tmp_path / "rig.yaml"
    r = calibrate(*lab_csv, out, "--rig", "lab-rig")
    assert r.returncode == 0, r.stderr
    fitted, text = load_params(out), out.read_text()
    m = re.search(r"mean WOB ([\d.]+) kg: slip torque ([\d.]+) N·m, breakaway torque ([\d.]+) N·m", r.stdout)
    assert m, r.stdout
    w, slip, brk = (float(x) for x in m.groups())
    assert abs(slip_torque(fitted, w) / slip - 1) < 1e-4 and abs(breakaway_torque(fitted, w) / brk - 1) < 1e-4
    for name in ("mu_s", "mu_d", "k", "Jb"):  # printed as written (5 significant digits)
        assert f"{name} {getattr(fitted, name):.5g} ± " in r.stdout, (name, r.stdout)
    assert m.group(0) in text
    for name, limit in (("period", 0.15), ("ssi", 0.15), ("slip torque", 0.10), ("breakaway torque", 0.10)):
        row = re.search(rf"{name}: log [^,]+, fitted rig [^,]+, ([-+\d.]+) %", r.stdout)
        assert row and abs(float(row.group(1))) <= 100 * limit, (name, r.stdout)
    keys = [line for line in text.splitlines() if line and not line.startswith("#")]
    assert all("  # " in line for line in keys), text  # every key says where it came from
    assert re.search(r"^Jt: 0.5  # from the lab-rig preset$", text, re.M) and re.search(
        r"^k: .*# fitted ± ", text, re.M
    )
    assert "correlated: Jb and k" in r.stdout
    assert "Cb 0.01 (kept: not identified from this log" in r.stdout, r.stdout  # Cb ±88 % on this log


def test_a_named_unidentified_parameter_is_written_anyway(lab_csv, tmp_path):
    out = tmp_path / "rig.yaml"  # Cb is not identified on this log (the test above)
    r = calibrate(*lab_csv, out, "--rig", "lab-rig", "--write-unidentified", "Cb")
    assert r.returncode == 0, r.stderr
    assert load_params(out).Cb != LAB_RIG.Cb and re.search(r"^Cb: .*written anyway", out.read_text(), re.M)
    bad = calibrate(*lab_csv, out, "--rig", "lab-rig", "--write-unidentified", "Jt")
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1 and "'Jt'" in bad.stderr


def test_a_lab_log_without_a_base_rig_is_refused_in_one_line(lab_csv, tmp_path):
    r = calibrate(*lab_csv, tmp_path / "rig.yaml")
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert "--params" in r.stderr and "default rig" in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "rig.yaml").exists()
    both = calibrate(*lab_csv, tmp_path / "rig.yaml", "--rig", "lab-rig", "--params", "config/lab_rig.yaml")
    assert both.returncode == 2 and len(both.stderr.strip().splitlines()) == 1 and "one base rig" in both.stderr


def test_a_log_too_short_for_the_string_keeps_k_jb_cb_and_still_fits_the_law(tmp_path):
    log, mapping = write_log(tmp_path, 0.3, 1.4)
    out = tmp_path / "rig.yaml"
    r = calibrate(log, mapping, out, "--params", "config/lab_rig.yaml")
    assert r.returncode == 0, r.stderr
    assert "k, Jb, Cb not identified from this log" in r.stdout and "at least 3 slides" in r.stdout, r.stdout
    fitted, text = load_params(out), out.read_text()
    assert (fitted.k, fitted.Jb, fitted.Cb) == (LAB_RIG.k, LAB_RIG.Jb, LAB_RIG.Cb)
    assert re.search(r"^k: 10.0  # not identified from this log.*from --params config/lab_rig.yaml$", text, re.M)
    mu_d, ci = (float(x) for x in re.search(r"mu_d ([\d.]+) ± ([\d.]+)", r.stdout).groups())
    assert (
        re.search(r"^mu_d: .*# fitted ± ", text, re.M)
        and abs(mu_d - 0.35) <= ci
        and mu_d == float(f"{fitted.mu_d:.5g}")
    )
    assert "check: the fitted rig simulated" in r.stdout  # made, and (the string being the base's) it says so
    assert "OUTSIDE" not in r.stdout or "the first suspects: k, Jb, Cb" in r.stdout


def test_with_the_law_scale_unknown_k_and_jb_are_kept_apart_but_their_ratio_is_written():
    """μs − μd known to ±50 % only: k, Jb, Cb are each not identified (their scale is the law's), the
    slides' half-period is (the scale cancels out of it): Jb and Cb are kept, k carries the ratio."""
    truth, (tr, bit, _, top, det, _), cal = law(0.3)
    span = cal.mu_s - cal.mu_d
    vague = BitRockLaw(cal.mu_s, cal.mu_d, cal.cutting_torque, 0.5 * span, 0.0)
    fit = fit_string(tr.t, bit, top, tr.truth.wob, det.phases, vague, LAB_RIG)
    assert set(fit.held) == {"Jb", "Cb"} and (fit.Jb, fit.Cb) == (LAB_RIG.Jb, LAB_RIG.Cb), fit
    assert "mu_s - mu_d" in fit.verdicts["Jb"].why and not fit.verdicts["k"].why, fit.verdicts
    assert abs((fit.k / fit.Jb) / (truth.k / truth.Jb) - 1) < 0.02 and any("half-period" in n for n in fit.notes)
    assert fit.params(LAB_RIG).k == fit.k and fit.params(LAB_RIG).Jb == LAB_RIG.Jb


def test_judge_names_the_correlated_partner_before_the_context():
    from drillstring_observer.core.rig.identify import judge

    cov = np.array([[1.0, 0.99, 0.0], [0.99, 1.0, 0.0], [0.0, 0.0, 1.0]]) * 1e-2
    values = np.array([0.1, 0.1, 1.0])
    v = judge(["a", "b", "c"], values, 1.96 * np.sqrt(np.diag(cov)), values, cov, "too few slides (4)")
    assert "correlated with b (ρ +0.99)" in v[0].text() and "±196 %" in v[0].text() and "limit ±25 %" in v[0].text()
    assert v[2].identified and v[2].text() == "± 19.6 %"
    wide = judge(["c"], np.array([1.0]), np.array([0.5]), np.array([1.0]), np.eye(1), "too few slides (4)")[0]
    assert wide.why == "too few slides (4)"
