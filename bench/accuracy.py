"""Model and observer figures quoted in docs/analysis.md: `python bench/accuracy.py`.

Prints the stick-slip metrics of the paper's scenarios (steady state), where
stick-slip disappears as the voltage rises, and the observer accuracy table.
"""

from __future__ import annotations

import dataclasses
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from drillstring_observer.core.estimation.batch import run
from drillstring_observer.core.estimation.design import design_observer
from drillstring_observer.core.estimation.observer import StreamingObserver
from drillstring_sim.core.params import DrillStringParams
from drillstring_sim.core.scenarios import Scenario, SensorNoise, preset, simulate


def metrics(v, wob, params=None, duration=160.0):
    sc = Scenario(
        duration=duration, voltage=((0.0, v),), weight_on_bit=((0.0, wob),), parameters=params or DrillStringParams()
    )
    tr = simulate(sc, rate=1000.0)
    m = tr.t >= duration - 100.0
    wb, st, t = tr.truth.bit_speed[m], tr.truth.stuck[m], tr.t[m]
    starts = t[1:][st[1:] & ~st[:-1]]
    period = float(np.mean(np.diff(starts))) if starts.size > 2 else float("nan")
    return (wb.max() - wb.min()) / (2 * wb.mean()), period, st.mean(), wb.max()


def model_table():
    print("## Stick-slip of the model (last 100 s of 160 s from rest, 1 kHz output)\n")
    print("| case | SSI | period [s] | bit stuck | max bit speed [rad/s] |")
    print("|---|---|---|---|---|")
    for label, args in [
        ("125 V, 15 t (Table 1)", (125, 15000)),
        ("200 V, 15 t", (200, 15000)),
        ("125 V, 8 t", (125, 8000)),
        ("125 V, 15 t, Ct 63.54, Cb 56.85", (125, 15000, DrillStringParams(Ct=63.54, Cb=56.85))),
    ]:
        ssi, per, st, mx = metrics(*args)
        print(f"| {label} | {ssi:.3f} | {per:.2f} | {100 * st:.1f} % | {mx:.2f} |")
    lo, hi = 200.0, 225.0
    while hi - lo > 0.25:
        mid = 0.5 * (lo + hi)
        if metrics(mid, 15000, duration=120.0)[2] > 0:
            lo = mid
        else:
            hi = mid
    print(
        f"\nAt 15 t, starting from rest, stick-slip disappears between {lo:.2f} V and {hi:.2f} V "
        f"(surface speed {hi / DrillStringParams().K:.2f} rad/s).\n"
    )


def rms(tr, z):
    m = tr.t > 5.0
    return (
        float(np.sqrt(np.mean((z[m, 2] - tr.truth.bit_speed[m]) ** 2))),
        float(np.sqrt(np.mean((z[m, -1] - tr.truth.tob[m]) ** 2))),
    )


def observer_table():
    p = DrillStringParams()
    print("## Observer accuracy on voltage-step (RMS error after 5 s)\n")
    print("| rate | noise σ(Ωt), σ(i) | design | variant | bit speed [rad/s] | Tob [N·m] |")
    print("|---|---|---|---|---|---|")
    for rate, noisy, design, variant in [
        (1000, False, "poles", "current"),
        (1000, False, "kalman", "current"),
        (100, True, "kalman", "current"),
        (100, True, "poles", "current"),
        (10, True, "kalman", "current"),
        (10, True, "poles", "current"),
        (100, False, "kalman", "torque"),
        (100, True, "kalman", "torque"),
        (10, True, "kalman", "torque"),
    ]:
        sc = preset("voltage-step")
        if noisy:
            sc = dataclasses.replace(sc, noise=SensorNoise(0.01, 0.1))
        tr = simulate(sc, rate=rate)
        d = design_observer(p, design, "paper", variant)
        t_ns = np.round(tr.t * 1e9).astype(np.int64)
        if variant == "current":
            res = run(d, p, t_ns, tr.truth.voltage, np.column_stack([tr.surface_speed, tr.motor_current]))
        else:
            res = run(d, p, t_ns, tr.motor_torque, tr.surface_speed[:, None])
        b, q = rms(tr, res.z)
        print(f"| {rate} Hz | {'0.01, 0.1' if noisy else 'none'} | {d.label} | {variant} | {b:.3g} | {q:.4g} |")
    # the two faces
    sc = dataclasses.replace(preset("voltage-step"), noise=SensorNoise(0.01, 0.1))
    tr = simulate(sc, rate=100.0)
    d = design_observer(p, "kalman")
    t_ns = np.round(tr.t * 1e9).astype(np.int64)
    y = np.column_stack([tr.surface_speed, tr.motor_current])
    res = run(d, p, t_ns, tr.truth.voltage, y)
    so = StreamingObserver(d, p)
    zs = np.array([so.step(int(a), float(b), c) for a, b, c in zip(t_ns, tr.truth.voltage, y)])
    rel = np.max(np.abs(zs - res.z), axis=0) / np.max(np.abs(zs), axis=0)
    print(
        f"\nStreaming `step` vs batch `run` (voltage-step, 100 Hz, noisy, kalman): max difference "
        f"{rel.max():.1e} of each state's range.\n"
    )


if __name__ == "__main__":
    t0 = time.perf_counter()
    model_table()
    observer_table()
    print(f"({time.perf_counter() - t0:.0f} s)")
