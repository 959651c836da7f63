"""Smoother accuracy and cost (issue 17): `python bench/smoother.py [--quick]`.

RMS error after 5 s of bit speed [rad/s] and torque-on-bit [N·m], noise σ(Ωt) 0.01 rad/s,
σ(i) 0.1 A, default tuning, for the causal filter, the linear RTS smoother and the
stick/slip-aware smoother and the auto choice between them (``--estimator auto``, the
default), all as drillstring_analyze runs them, on voltage-step (seed 1, where the defaults were tuned) and, not
tuned on, voltage-step seeds 2 and 3, perturbed-wob and `deep-well-wob` (Jt 2500, Jb 400,
Ct = Cb = 60, k 150; WOB 15 t -> 20 t at 20 s; seed 2) and the `lab-rig` preset (same
noise). Then the time of the filter, the RTS
smoother and the stick/slip-aware smoother (as drillstring_analyze runs them: chunks of
131072 samples) on a 1 h, 100 Hz log of voltage-step simulated for the hour (wall and this
process's CPU seconds; "it adds": over the filter, "over RTS": over the RTS smoother; the load
average at the start). ``--quick``: the timing only; ``--accuracy``: the accuracy only;
``--sets a,b``: some accuracy sets; ``--rate R``: the timing log's rate; ``--unseen``: the accuracy on sets and rates
the auto
choice's limit was not placed on; ``--loglik``: the likelihood test auto does not use; ``--hours H``.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from drillstring_observer.core.estimation.batch import run
from drillstring_observer.core.estimation.design import design_observer
from drillstring_observer.core.estimation.observer import ObserverOptions
from drillstring_observer.core.smoothing import make_smoother
from drillstring_observer.core.smoothing.rts import steady
from drillstring_observer.core.smoothing.stick.model import default_config, stick_model, stuck_mask
from drillstring_observer.core.smoothing.stick.passes import filter_states
from drillstring_sim.core.scenarios import DEEP_WELL, Scenario, SensorNoise, preset, simulate

NOISE = SensorNoise(0.01, 0.1)
SCENARIOS = {
    "voltage-step": dataclasses.replace(preset("voltage-step"), noise=NOISE),
    "voltage-step seed 2": dataclasses.replace(preset("voltage-step"), noise=NOISE, seed=2),
    "voltage-step seed 3": dataclasses.replace(preset("voltage-step"), noise=NOISE, seed=3),
    "perturbed-wob": dataclasses.replace(preset("perturbed-wob"), noise=NOISE),
    "deep-well-wob": Scenario(
        name="deep-well-wob",
        duration=60.0,
        parameters=DEEP_WELL,
        seed=2,
        noise=NOISE,
        weight_on_bit=((0.0, 15000.0), (20.0, 20000.0)),
    ),
    "lab-rig": dataclasses.replace(preset("lab-rig"), noise=NOISE),
}


def inputs(tr, variant):
    if variant == "current":
        return tr.truth.voltage, np.column_stack([tr.surface_speed, tr.motor_current])
    return tr.motor_torque, tr.surface_speed[:, None]


def smooth(d, p, t_ns, u, y, rate, chunk=1 << 17, estimator="rts", keep=None):
    sm = make_smoother(estimator, d, p, ObserverOptions(sample_period=1 / rate))
    parts = [sm.feed(t_ns[a : a + chunk], u[a : a + chunk], y[a : a + chunk]) for a in range(0, t_ns.size, chunk)]
    z = np.concatenate([*parts, sm.finish()])
    if keep is not None:
        keep.append(sm)
    return z


def rms(tr, z):
    m = tr.t > 5.0
    with np.errstate(all="ignore"):
        return (
            float(np.sqrt(np.mean((z[m, 2] - tr.truth.bit_speed[m]) ** 2))),
            float(np.sqrt(np.mean((z[m, -1] - tr.truth.tob[m]) ** 2))),
        )


def accuracy(sets=None, rates=(100.0, 10.0), table=None):
    """RMS after 5 s per set, rate and variant: filter, RTS, stick/slip-aware, auto (as
    drillstring_analyze runs them), with auto's share of stick/slip-aware rows and edge jump J."""
    print(
        "| scenario | case | filter | RTS | stick/slip-aware | auto | auto: stick share, J | auto / min(RTS, stick) |"
    )
    print("|---|---|---|---|---|---|---|---|")
    table = table or SCENARIOS
    for name in sets or table:
        sc = table[name]
        p = sc.parameters
        for rate in rates:
            tr = simulate(sc, rate=rate)
            t_ns = np.round(tr.t * 1e9).astype(np.int64)
            for variant in ("current", "torque"):
                d = design_observer(p, "kalman", "paper", variant)
                u, y = inputs(tr, variant)
                zf = run(d, p, t_ns, u, y, ObserverOptions(sample_period=1 / rate)).z
                sm = []
                zs, zk, za = (smooth(d, p, t_ns, u, y, rate, estimator=e, keep=sm) for e in ("rts", "smoother", "auto"))
                r = [rms(tr, z) for z in (zf, zs, zk, za)]
                cells = " | ".join("{:.3f}, {:.{}f}".format(*x, 0 if x[1] > 20 else 2) for x in r)
                jumps = ", ".join(f"{c.jump:.2f}" for c in sm[2].choices)
                ratio = r[3][0] / min(r[1][0], r[2][0])
                print(
                    f"| {name} | {variant} {rate:g} Hz | {cells} | {100 * sm[2].rows[0] / sm[2].rows[1]:.0f} %, "
                    f"{jumps} | "
                    f"{ratio:.2f} |",
                    flush=True,
                )


def loglik(sets=None):
    """What did not work for auto: the log-likelihood of the real measurements under the stick
    model's time-varying filter (the pass's starting stuck mask) minus the linear filter's
    (the same model with the Tob walk of the tuning in both modes, no pseudo-measurements),
    over the whole log from the RTS state and steady covariance at its first sample."""
    print("| scenario | case | RTS | stick/slip-aware | better | loglik stick − linear (per sample) |")
    print("|---|---|---|---|---|---|")
    for name in sets or SCENARIOS:
        sc = SCENARIOS[name]
        p = sc.parameters
        for rate in (100.0, 10.0):
            tr = simulate(sc, rate=rate)
            t_ns = np.round(tr.t * 1e9).astype(np.int64)
            for variant in ("current", "torque"):
                d, h = design_observer(p, "kalman", "paper", variant), 1 / rate
                u, y = inputs(tr, variant)
                zs, zk = (smooth(d, p, t_ns, u, y, rate, estimator=e) for e in ("rts", "smoother"))
                cfg, s = default_config(d, h), d.system.state_scale
                st = stuck_mask(zs[:, 2], y[:, 0], h, cfg)[0]
                P0, x0 = steady(d, h)[4] / np.outer(s, s), zs[0] / s
                with np.errstate(all="ignore"):
                    ll = [
                        filter_states(stick_model(d, p, h, c, u, y, zs), x0, u, y, P0, m, None, True)[4]
                        for c, m in (
                            (cfg, st),
                            (dataclasses.replace(cfg, slide_walk=1.0, stuck_walk=1.0), np.zeros_like(st)),
                        )
                    ]
                r = [rms(tr, z) for z in (zs, zk)]
                better = "stick" if r[1][0] < r[0][0] else "RTS"
                print(
                    f"| {name} | {variant} {rate:g} Hz | {r[0][0]:.3f} | {r[1][0]:.3f} | {better} | "
                    f"{ll[0] - ll[1]:.1f} ({(ll[0] - ll[1]) / y.shape[0]:.3f}) |",
                    flush=True,
                )


# sets and rates the auto choice's limit was not placed on (``--unseen``)
UNSEEN = {n: dataclasses.replace(preset(n), noise=NOISE) for n in ("wob-step", "damping", "stick-slip")}
UNSEEN.update({f"deep-well-wob seed {k}": dataclasses.replace(SCENARIOS["deep-well-wob"], seed=k) for k in (1, 3)})
UNSEEN["lab-rig seed 2"] = dataclasses.replace(SCENARIOS["lab-rig"], seed=2)
UNSEEN["voltage-step 600 s"] = dataclasses.replace(SCENARIOS["voltage-step"], duration=600.0)  # 5 windows of the pass
UNSEEN_RATES = (100.0, 50.0, 20.0, 10.0)


def hour_log(hours, rate):
    """voltage-step simulated for ``hours`` (not tiled: a tiled log repeats its stick-slip
    cycles exactly, which flatters the stick/slip pass's reuse of run schedules)."""
    sc = dataclasses.replace(SCENARIOS["voltage-step"], duration=hours * 3600.0)
    tr = simulate(sc, rate=rate)
    return sc.parameters, tr, np.round(tr.t * 1e9).astype(np.int64)


def best_of(reps, f, *args, **kw):
    """(wall, CPU) seconds of the fastest of ``reps`` calls f(*args, **kw) (CPU: this process's)."""
    best = (np.inf, np.inf)
    for _ in range(reps):
        t0, c0 = time.perf_counter(), time.process_time()
        f(*args, **kw)
        best = min(best, (time.perf_counter() - t0, time.process_time() - c0))
    return best


def timing(hours=1.0, rate=100.0):
    """Wall / CPU s of each estimator on a log of ``hours`` at ``rate`` Hz (auto: the default)."""
    p, tr, t_ns = hour_log(hours, rate)
    opts = ObserverOptions(sample_period=1 / rate)
    print(
        f"\n## Cost on a {hours:g} h, {rate:g} Hz log (voltage-step simulated; chunks of 131072 samples; best of 3, "
        f"wall / CPU s; load average {os.getloadavg()[0]:.2f})\n"
    )
    print(
        "| variant | filter (batch) | RTS smoother (filter + backward) | ratio | RTS adds | stick/slip-aware | it "
        "adds | "
        "over RTS | auto (default) |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for variant in ("current", "torque"):
        d = design_observer(p, "kalman", "paper", variant)
        u, y = inputs(tr, variant)
        tf = best_of(3, run, d, p, t_ns, u, y, opts)
        ts = best_of(3, smooth, d, p, t_ns, u, y, rate)
        tk = best_of(3, smooth, d, p, t_ns, u, y, rate, estimator="smoother")
        ta = best_of(3, smooth, d, p, t_ns, u, y, rate, estimator="auto")
        cells = [f"{a[0]:.3f} / {a[1]:.3f}" for a in (tf, ts)]
        print(
            f"| {variant} | {cells[0]} | {cells[1]} | {ts[0] / tf[0]:.2f} / {ts[1] / tf[1]:.2f} | "
            f"{ts[0] - tf[0]:.3f} / {ts[1] - tf[1]:.3f} | {tk[0]:.2f} / {tk[1]:.2f} | "
            f"{tk[0] - tf[0]:.2f} / {tk[1] - tf[1]:.2f} | {tk[0] - ts[0]:.2f} / {tk[1] - ts[1]:.2f} | "
            f"{ta[0]:.2f} / {ta[1]:.2f} |",
            flush=True,
        )


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="the timing only")
    ap.add_argument("--accuracy", action="store_true", help="the accuracy only")
    ap.add_argument("--sets", default=None, help=f"comma list of accuracy sets (default all: {', '.join(SCENARIOS)})")
    ap.add_argument(
        "--unseen",
        action="store_true",
        help="accuracy on sets and rates auto's limit was not placed on, "
        f"at {', '.join(f'{r:g}' for r in UNSEEN_RATES)} Hz: {', '.join(UNSEEN)}",
    )
    ap.add_argument(
        "--loglik", action="store_true", help="the log-likelihood comparison auto does not use (what did not work)"
    )
    ap.add_argument("--hours", type=float, default=1.0, help="length of the timing log (h)")
    ap.add_argument("--rate", type=float, default=100.0, help="sample rate of the timing log (Hz)")
    args = ap.parse_args(argv)
    sets = args.sets.split(",") if args.sets else None
    unknown = set(sets or ()) - set(SCENARIOS)
    if unknown:
        raise SystemExit(f"--sets: unknown {', '.join(sorted(unknown))}; sets: {', '.join(SCENARIOS)}")
    if args.loglik:
        return loglik(sets)
    if args.unseen:
        return accuracy(rates=UNSEEN_RATES, table=UNSEEN)
    if not args.quick:
        accuracy(sets)
    if not args.accuracy:
        timing(args.hours, args.rate)


if __name__ == "__main__":
    main()
