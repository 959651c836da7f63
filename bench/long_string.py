"""Long strings (issue 23): the bit speed from the surface on distributed-string logs, `python bench/long_string.py`.

Every log: the distributed simulator (drillstring_sim.core.distributed), 120 s at 100 Hz, the house's sensor noise
(σ(Ωt) 0.01 rad/s, σ(i) 0.1 A; a speed-controlled drive's torque read as its current K·i), the string of
config/rig_geometry.yaml (5" pipe, 200 m of 9" collars, 12¼" hole) at the length given. Two estimators on the
same logs, neither told anything but the geometry:

* ``wave``: drillstring_observer.core.wave (the wave relation, offline: the whole log), fed the surface speed and
  the drive torque (surface torque, or K·i from the motor current);
* ``today``: ``drillstring_analyze``'s default (the auto smoother on the two-inertia model of the same geometry,
  ``from_geometry``), the torque variant for speed-controlled drives, the current variant for the DC motor.

Figures (drillstring_observer.core.wave.scores): bit-speed RMS error after 5 s in % of the mean surface speed
(target ≤ 10), stick-phase recall (≥ 0.95) and false share (≤ 0.05) of the detector run on the estimate against
the detector on the true bit speed, the mean classified-window SSI's error (≤ 10 %), and the torque-on-bit RMS
error in % of the mean torque on bit. The last rows give the wave estimator a geometry that is off, or tell it
the wall friction (from the off-bottom torque, ``WaveString.from_geometry(..., wall_friction=)``).
``--quick``: 3 cases, 60 s. ``--output FILE``: the markdown table there too; ``--rate R``: logs at R Hz;
``--cases "a;b"``: only the cases whose name holds a or b.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from drillstring_observer.core.analysis import AnalysisConfig, Signals, analyze
from drillstring_observer.core.wave import WaveString, choose_estimator, estimate
from drillstring_observer.core.wave.scores import scores
from drillstring_sim.core.distributed import DcMotor, rig_geometry, simulate_string, stiff_control, string_preset
from drillstring_sim.core.params import from_geometry
from drillstring_sim.core.scenarios import SensorNoise

ELECTRIC = ("r", "l", "Km", "n", "epsilon", "depth_of_cut", "mu_s", "mu_d", "Rbit")


def cases(quick: bool) -> dict:
    base = string_preset("string-3km")
    at = {}
    for km, speed in ((0.5, 2.0), (1.0, 2.0), (3.0, 2.0), (5.0, 3.0), (5.0, 1.5)):
        g = rig_geometry(km * 1000.0)
        model = base.replace(geometry=g).model()
        at[f"{km:g} km, stiff PI {speed:g} rad/s"] = base.replace(
            geometry=g, drive=stiff_control(model, ((0.0, speed),))
        )
    at["1 km, DC motor 60 V"] = base.replace(geometry=rig_geometry(1000.0), drive=DcMotor(((0.0, 60.0),)))
    at["3 km, DC motor 60 V"] = string_preset("string-3km-dc")
    at["3 km, stiff PI, 80 elements, wall friction 2 N·m/m"] = base.replace(elements=80, wall_friction=2.0)
    for excess in (0.25, 1.0):
        at[f"3 km, wall friction 2 N·m/m, static +{excess:.0%} (Stribeck 1 rad/s), not told"] = base.replace(
            wall_friction=2.0, wall_weakening=(excess, 1.0)
        )
    at["1 km, stiff PI, 20 elements, Stribeck bit (1 rad/s)"] = string_preset("string-1km").replace(
        elements=20, stribeck=1.0
    )
    at["5 km, DC motor 90 V, 60 elements"] = string_preset("string-3km-dc").replace(
        geometry=rig_geometry(5000.0), elements=60, drive=DcMotor(((0.0, 90.0),))
    )
    at["3 km, 60 m collars, thin mud, Stribeck bit: two stops a cycle"] = string_preset("string-3km-mixed")
    at["3 km, 20 m collars, thin mud, Stribeck bit: higher modes, a stop a second (160 elements)"] = string_preset(
        "string-3km-higher"
    )
    at["3 km, noise x10 (0.1 rad/s, 1 A)"] = base.replace(noise=SensorNoise(0.1, 1.0))
    g3 = base.geometry
    at["3 km, estimator told Lp +5 %"] = (base, WaveString.from_geometry(dataclasses.replace(g3, Lp=1.05 * g3.Lp)))
    at["3 km, estimator told Jm -20 %"] = (base, WaveString.from_geometry(dataclasses.replace(g3, Jm=0.8 * g3.Jm)))
    walled = at["3 km, stiff PI, 80 elements, wall friction 2 N·m/m"]
    at["3 km, wall friction 2 N·m/m, estimator told it"] = (walled, WaveString.from_geometry(g3, wall_friction=2.0))
    tp = string_preset("string-tapered")
    at['2.5 km tapered (5⅞" pipe, heavy-weight, 8" collars), Stribeck bit, 40 rpm'] = (
        tp,
        WaveString.from_geometry(tp.geometry),
    )
    untold = dataclasses.replace(tp.geometry, sections=())
    at["the same, estimator not told the heavy-weight pipe"] = (tp, WaveString.from_geometry(untold))
    if quick:
        keep = ("1 km, stiff PI 2 rad/s", "3 km, DC motor 60 V", "5 km, stiff PI 3 rad/s")
        at = {k: v.replace(duration=60.0) for k, v in at.items() if k in keep}
    return {k: v if isinstance(v, tuple) else (v, WaveString.from_geometry(v.geometry)) for k, v in at.items()}


def today(log) -> tuple[np.ndarray, str]:
    scn = log.scenario
    params = from_geometry(scn.geometry, **{k: getattr(scn.params, k) for k in ELECTRIC})
    dc = isinstance(scn.drive, DcMotor)
    sig = Signals(
        t_ns=np.round(log.t * 1e9).astype(np.int64),
        surface_speed=log.surface_speed_measured,
        motor_current=log.current_measured if dc else None,
        motor_voltage=log.command if dc else None,
        surface_torque=None if dc else log.drive_torque_measured,
    )
    res = analyze(sig, params, AnalysisConfig())
    return res.bit_speed_est, res.torque_on_bit_est, res.variant


def tob_pct(log, tob: np.ndarray) -> float:
    """RMS torque-on-bit error after 5 s, % of the mean true torque on bit."""
    m = np.isfinite(tob) & (log.t >= 5.0)
    return 100.0 * float(np.sqrt(np.mean((tob[m] - log.tob[m]) ** 2)) / np.mean(log.tob[m]))


def row(name: str, scn, told, rate: float = 100.0) -> dict:
    t0 = time.perf_counter()
    log = simulate_string(scn, rate=rate)
    sim_s = time.perf_counter() - t0
    args = (log.t, log.bit_speed, log.stuck, log.surface_speed_measured)
    est = estimate(told, log.t, log.surface_speed_measured, log.drive_torque_measured)
    bit_today, tob_today, variant = today(log)
    choice = choose_estimator(scn.geometry, rate=log.rate)
    return {
        "case": name,
        "tau": WaveString.from_geometry(scn.geometry).total_travel_time,
        "choice": choice.kind,
        "variant": getattr(variant, "value", variant),
        "lag": est.lag,
        "sim_s": sim_s,
        "wave": {**scores(*args, est.bit_speed), "tob_pct": tob_pct(log, est.torque_on_bit)},
        "today": {**scores(*args, bit_today), "tob_pct": tob_pct(log, tob_today)},
    }


def fmt(r: dict) -> str:
    def cell(s: dict) -> str:
        head = f"{s['rms_pct']:.1f} | {s['recall']:.2f} | {s['false_share']:.2f}"
        return f"{head} | {s['ssi_err_pct']:.1f} | {s['tob_pct']:.0f}"

    w = r["wave"]
    period = f"{w['period']:.1f}" if np.isfinite(w.get("period", np.nan)) else "-"
    return (
        f"| {r['case']} | {r['tau']:.2f} | {period} | {w['stuck_share']:.2f} | {w['phases']} | {r['variant']} | "
        f"{cell(w)} | {cell(r['today'])} | {r['lag']:.2f} | {r['choice']} |"
    )


HEADER = (
    "| case | τ s | period s | stuck | phases | variant | wave RMS % | recall | false | SSI err % | TOB % "
    "| today RMS % | recall | false | SSI err % | TOB % | live lag s | auto choice |\n"
    "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--output", type=Path)
    ap.add_argument("--rate", type=float, default=100.0, help="sample rate of the logs [Hz]")
    ap.add_argument("--cases", default="", help="only the cases whose name contains one of these, separated by ;")
    a = ap.parse_args(argv)
    lines = [HEADER]
    print(HEADER, flush=True)
    wanted = [w for w in a.cases.split(";") if w]
    for name, (scn, told) in cases(a.quick).items():
        if wanted and not any(w in name for w in wanted):
            continue
        line = fmt(row(name, scn, told, a.rate))
        lines.append(line)
        print(line, flush=True)
    if a.output:
        a.output.write_text("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
