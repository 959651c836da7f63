"""Smoother accuracy and cost (issue 17): `python bench/smoother.py [--quick]`.

RMS error after 5 s of bit speed [rad/s] and torque-on-bit [N·m], noise σ(Ωt) 0.01 rad/s,
σ(i) 0.1 A, default tuning, for the causal filter, the linear RTS smoother and the
stick/slip-aware smoother, on voltage-step (seed 1, where the defaults were tuned) and, not
tuned on, voltage-step seeds 2 and 3, perturbed-wob and `deep-well-wob` (Jt 2500, Jb 400,
Ct = Cb = 60, k 150; WOB 15 t -> 20 t at 20 s; seed 2) and the `lab-rig` preset (same
noise). Then the time of the filter, the RTS
smoother and the stick/slip-aware smoother (as drillstring_analyze runs them: chunks of
131072 samples) on a 1 h, 100 Hz log. ``--quick``: the timing only; ``--accuracy``: the accuracy only; ``--hours H``.
"""

from __future__ import annotations

import dataclasses
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from drillstring_observer.core.analysis import make_smoother
from drillstring_observer.core.batch_observer import run
from drillstring_observer.core.design import design_observer
from drillstring_observer.core.observer import ObserverOptions
from drillstring_observer.core.smoother import steady
from drillstring_observer.core.stick_smoother import default_config, stick_smooth_segment
from drillstring_sim.core.scenarios import DEEP_WELL, Scenario, SensorNoise, preset, simulate

NOISE = SensorNoise(0.01, 0.1)
SCENARIOS = {
    "voltage-step": dataclasses.replace(preset("voltage-step"), noise=NOISE),
    "voltage-step seed 2": dataclasses.replace(preset("voltage-step"), noise=NOISE, seed=2),
    "voltage-step seed 3": dataclasses.replace(preset("voltage-step"), noise=NOISE, seed=3),
    "perturbed-wob": dataclasses.replace(preset("perturbed-wob"), noise=NOISE),
    "deep-well-wob": Scenario(name="deep-well-wob", duration=60.0, parameters=DEEP_WELL, seed=2, noise=NOISE,
                              weight_on_bit=((0.0, 15000.0), (20.0, 20000.0))),
    "lab-rig": dataclasses.replace(preset("lab-rig"), noise=NOISE),
}


def inputs(tr, variant):
    if variant == "current":
        return tr.truth.voltage, np.column_stack([tr.surface_speed, tr.motor_current])
    return tr.motor_torque, tr.surface_speed[:, None]


def smooth(d, p, t_ns, u, y, rate, chunk=1 << 17, estimator="rts"):
    sm = make_smoother(estimator, d, p, ObserverOptions(sample_period=1 / rate))
    parts = [sm.feed(t_ns[a : a + chunk], u[a : a + chunk], y[a : a + chunk]) for a in range(0, t_ns.size, chunk)]
    return np.concatenate([*parts, sm.finish()])


def rms(tr, z):
    m = tr.t > 5.0
    return (float(np.sqrt(np.mean((z[m, 2] - tr.truth.bit_speed[m]) ** 2))), float(np.sqrt(np.mean((z[m, -1] - tr.truth.tob[m]) ** 2))))


def accuracy():
    print("| scenario | case | filter | RTS | stick/slip-aware | stick pass time |")
    print("|---|---|---|---|---|---|")
    for name, sc in SCENARIOS.items():
        p = sc.parameters
        for rate in (100.0, 10.0):
            tr = simulate(sc, rate=rate)
            t_ns = np.round(tr.t * 1e9).astype(np.int64)
            for variant in ("current", "torque"):
                d = design_observer(p, "kalman", "paper", variant)
                u, y = inputs(tr, variant)
                zf = run(d, p, t_ns, u, y, ObserverOptions(sample_period=1 / rate)).z
                zs = smooth(d, p, t_ns, u, y, rate)
                t0 = time.perf_counter()
                zk = stick_smooth_segment(d, p, 1 / rate, u, y, zs, steady(d, 1 / rate)[4], default_config(d, 1 / rate))
                dt = time.perf_counter() - t0
                cells = " | ".join("{:.3f}, {:.0f}".format(*rms(tr, z)) for z in (zf, zs, zk))
                print(f"| {name} | {variant} {rate:g} Hz | {cells} | {dt:.2f} s / {tr.t[-1]:.0f} s |", flush=True)


def timing(hours=1.0, rate=100.0):
    sc = SCENARIOS["voltage-step"]
    tr = simulate(sc, rate=rate)
    reps = int(np.ceil(hours * 3600 / 60.0))
    p = sc.parameters
    print(f"\n## Cost on a {hours:g} h, {rate:g} Hz log (voltage-step tiled; chunks of 131072 samples; best of 3)\n")
    print("| variant | filter (batch) | RTS smoother (filter + backward) | ratio | RTS adds | stick/slip-aware | it adds |")
    print("|---|---|---|---|---|---|---|")
    for variant in ("current", "torque"):
        d = design_observer(p, "kalman", "paper", variant)
        u, y = inputs(tr, variant)
        u, y = np.tile(u[:-1], reps), np.tile(y[:-1], (reps, 1))
        t_ns = np.arange(u.size, dtype=np.int64) * int(round(1e9 / rate))
        tf = ts = tk = np.inf
        for _ in range(3):
            t0 = time.perf_counter()
            run(d, p, t_ns, u, y, ObserverOptions(sample_period=1 / rate))
            tf = min(tf, time.perf_counter() - t0)
            t0 = time.perf_counter()
            smooth(d, p, t_ns, u, y, rate)
            ts = min(ts, time.perf_counter() - t0)
        t0 = time.perf_counter()
        smooth(d, p, t_ns, u, y, rate, estimator="smoother")
        tk = time.perf_counter() - t0  # once: it takes tens of seconds
        print(f"| {variant} | {tf:.3f} s | {ts:.3f} s | {ts / tf:.2f} | {ts - tf:.3f} s | {tk:.1f} s | {tk - tf:.1f} s |", flush=True)


if __name__ == "__main__":
    if "--quick" not in sys.argv:
        accuracy()
    if "--accuracy" in sys.argv:
        sys.exit(0)
    timing(float(sys.argv[sys.argv.index("--hours") + 1]) if "--hours" in sys.argv else 1.0)
