"""``drillstring_calibrate`` end to end on logs whose truth is known (issue 26): the written file against
the truth, and the tool's own check (the fitted rig simulated at the log's operating point) against the log.

Cases (seeds 1-5 each):

* ``lab Tc=0``, ``lab Tc=0.3``: the lab rig with k +20 %, Jb -15 %, 15 V, WOB 80 kg varying ±15 % cycle to
  cycle (test/lab_logs.py), 30 s at 1 kHz, bit speed and TOB measured with noise; base ``--rig lab-rig``;
* ``field measured``: Table 1-2 with k +20 %, Jb -15 %, WOB steps 12/16/20 t, 90 s at 100 Hz, bit speed and
  TOB measured with noise (test/observer/test_string_fit.py); no base given (the default is the field rig);
* ``field observer``: Table 1-2 with μs 0.72, μd 0.52, WOB steps 15/20/25 t, noisy surface signals only, the
  law from the observer's estimates (test/observer/test_calibration.py's tool case).

Prints, per case, the worst |error| over the seeds of μs, μd, the slip and breakaway torques at the log's
mean WOB (the file's law against the truth's), k and Jb (when fitted), and of the check's rows.

    PYTHONPATH=. python bench/calibration_fit.py
"""

from __future__ import annotations

import contextlib
import io
import re
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / "test"), str(ROOT / "test" / "observer")]

from helpers import NOISE
from lab_logs import lab_log, lab_truth

from drillstring_observer.cli.calibrate import main as calibrate
from drillstring_sim.core.bit_rock import breakaway_torque, slip_torque
from drillstring_sim.io.config import load_params

MAP = """time: {column: Time, unit: s}
signals:
  surface_speed: {column: SURF, unit: rad/s}
  bit_speed: {column: BIT, unit: rad/s}
  torque_on_bit: {column: TOB, unit: N.m}
  weight_on_bit: {column: WOB, unit: kg}
"""
ROWS = ("period", "ssi", "stuck share", "slide duration", "slip torque", "breakaway torque")


def _csv(folder: Path, tr, bit, tob, top) -> list[str]:
    rows = np.column_stack([tr.t, top, bit, tob, tr.truth.wob])
    (folder / "log.csv").write_text(
        "Time,SURF,BIT,TOB,WOB\n" + "\n".join(",".join(f"{v:.9g}" for v in r) for r in rows) + "\n"
    )
    (folder / "map.yaml").write_text(MAP)
    return [str(folder / "log.csv"), "--map", str(folder / "map.yaml")]


def case(name: str, seed: int, folder: Path):
    """(truth, the tool's arguments before --output, the log's mean WOB [kg])."""
    if name.startswith("lab"):
        truth = lab_truth(0.0 if name.endswith("0") else 0.3)
        tr, bit, tob, top = lab_log(truth, seed=seed)
        base = ["--rig", "lab-rig"] if "main_src" not in __file__ else ["--params", str(ROOT / "config/lab_rig.yaml")]
        return truth, _csv(folder, tr, bit, tob, top) + base, float(np.mean(tr.truth.wob))
    if name == "field measured":
        from test_string_fit import measured

        _, truth, tr, bit, tob, top = measured("table", seed=seed)
        return truth, _csv(folder, tr, bit, tob, top), float(np.mean(tr.truth.wob))
    from drillstring_sim.core.params import DrillStringParams
    from drillstring_sim.core.scenarios import Scenario, simulate
    from drillstring_sim.io.sim_bag import write_trajectory

    truth = DrillStringParams(mu_s=0.72, mu_d=0.52)
    wobs = ((0.0, 15000.0), (30.0, 20000.0), (60.0, 25000.0))
    sc = Scenario(duration=90.0, weight_on_bit=wobs, parameters=truth, noise=NOISE, seed=seed)
    tr = simulate(sc, rate=100.0)
    write_trajectory(tr, folder / "bag")
    return truth, [str(folder / "bag")], float(np.mean(tr.truth.wob))


def one(name: str, seed: int) -> dict[str, float]:
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        truth, args, w = case(name, seed, folder)
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            rc = calibrate([*args, "--output", str(folder / "fit.yaml")])
        text = out.getvalue()
        if rc != 0:
            raise SystemExit(f"{name} seed {seed}: exit {rc}\n{text}")
        fitted = load_params(folder / "fit.yaml")
    err = {
        "mu_s": fitted.mu_s / truth.mu_s - 1,
        "mu_d": fitted.mu_d / truth.mu_d - 1,
        "law slip torque": slip_torque(fitted, w) / slip_torque(truth, w) - 1,
        "law breakaway torque": breakaway_torque(fitted, w) / breakaway_torque(truth, w) - 1,
    }
    if "string from the measured bit speed" in text:
        err.update({"k": fitted.k / truth.k - 1, "Jb": fitted.Jb / truth.Jb - 1})
    for row in ROWS:
        r = re.search(rf"  {row}: log [^,]+, fitted rig [^,]+, ([-+\d.]+) %", text)
        err[f"check {row}"] = float(r.group(1)) / 100 if r else float("nan")
    return err


def main() -> None:
    for name in ("lab Tc=0", "lab Tc=0.3", "field measured", "field observer"):
        errs = [one(name, seed) for seed in range(1, 6)]
        cells = []
        for key in errs[0]:
            vals = np.array([e[key] for e in errs])
            if np.isfinite(vals).any():
                cells.append(f"{key} {100 * np.nanmax(np.abs(vals)):.2f} %")
        print(f"{name:15s} worst |error| over 5 seeds: " + ", ".join(cells))


if __name__ == "__main__":
    main()
