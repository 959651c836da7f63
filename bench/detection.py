"""Stick-slip detection figures of docs/analysis.md (issue 12), with the detector's defaults:

    python bench/detection.py

Per preset: true stick phases (the simulator's own stuck state) found (recall), detected
phases that overlap no true one (false share), the period against the true one, on the signal
a rig would have there: the lab rig's measured bit speed (1 kHz, ±4 rpm noise and spikes), the
Kalman estimate from noisy surface signals (σ(Ωt) 0.01 rad/s, σ(i) 0.1 A, 100 Hz) for the field
presets and the deep well, each with the current and the torque variant; then how fast the class
follows a change (in periods of the measured stick-slip); then, on cycles that vary like a rig's
(issue 24: the presets lab-rig-varying and field-varying, random WOB ±15 % and μs from stop to stop;
and ``cycle_train`` signals where 6 % of the cycles do not reach zero), the events a minute after the
onset and the share of the time whose class is the one judged on the true bit speed, against the class
judged over one period as before.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from drillstring_observer.core.detection.config import SEVERITY_LEVEL
from drillstring_observer.core.detection.detector import DetectorConfig, detect
from drillstring_observer.core.estimation.batch import run
from drillstring_observer.core.estimation.design import design_observer
from drillstring_observer.core.estimation.observer import ObserverOptions
from drillstring_observer.core.smoothing import make_smoother
from drillstring_sim.core.scenarios import SensorNoise, preset, simulate
from drillstring_sim.core.variation import cycle_train

RPM = 2 * np.pi / 60
NOISE = SensorNoise(0.01, 0.1)


def stamps(traj):
    return np.round(traj.t * 1e9).astype(np.int64)


def estimate(traj, variant, estimator="filter"):
    """The bit speed estimate: the causal filter (the live node's), the RTS smoother (analyze's
    default, ``rts``) or the stick/slip-aware smoother (``smoother``)."""
    p = traj.scenario.parameters
    d = design_observer(p, "kalman", variant=variant)
    u, y = (
        (traj.truth.voltage, np.column_stack([traj.surface_speed, traj.motor_current]))
        if variant == "current"
        else (traj.motor_torque, traj.surface_speed[:, None])
    )
    if estimator == "filter":
        return run(d, p, stamps(traj), u, y).z[:, 2]
    sm = make_smoother(estimator, d, p, ObserverOptions())
    z = np.concatenate([sm.feed(stamps(traj), u, y), sm.finish()])
    return z[:, 2]


def measured(traj, seed=3):
    rng = np.random.default_rng(seed)
    b = traj.truth.bit_speed + rng.normal(0.0, 4 * RPM, traj.t.size)
    hit = rng.random(traj.t.size) < 0.002
    b[hit] += rng.choice([-1.0, 1.0], hit.sum()) * rng.uniform(20.0, 80.0, hit.sum()) * RPM
    return b


def true_phases(traj, after):
    st, t = traj.truth.stuck, traj.t
    on = np.flatnonzero(st & ~np.r_[False, st[:-1]])
    off = np.flatnonzero(~st & np.r_[False, st[:-1]])
    return [
        (t[a], t[off[np.searchsorted(off, a)]] if np.searchsorted(off, a) < off.size else t[-1])
        for a in on
        if t[a] >= after
    ]


def score(traj, bit, after):
    res = detect(stamps(traj), bit, traj.surface_speed)
    truth, every = true_phases(traj, after), true_phases(traj, 0.0)
    det = [p for p in res.phases if p[0] >= after]
    hit = sum(any(a < e and c < b for c, e in det) for a, b in truth)
    false = sum(not any(a < e and c < b for a, b in every) for c, e in det)
    period = np.median([c.period for c in res.cycles if c.start >= after])
    true_period = np.median(np.diff([a for a, _ in truth]))
    first = res.events[0] if res.events else None
    return len(truth), hit / len(truth), false / max(len(det), 1), period, true_period, first


def main() -> None:
    print("| preset | signal | true stick phases | recall | false | period (true) | first event |")
    print("|---|---|---|---|---|---|---|")
    lab = simulate(preset("lab-rig"), rate=1000.0)
    rows = [("lab-rig", "measured bit speed, 1 kHz", lab, measured(lab), 1.0)]
    lab_v = simulate(preset("lab-rig-varying"), rate=1000.0)
    rows.append(("lab-rig-varying", "measured bit speed, 1 kHz", lab_v, measured(lab_v), 1.0))
    for name in ("voltage-step", "wob-step", "damping", "perturbed-wob", "deep-well", "field-varying"):
        traj = simulate(dataclasses.replace(preset(name), noise=NOISE), rate=100.0)
        after = 30.0 if name == "deep-well" else 5.0
        for variant in ("current", "torque"):
            for estimator in ("filter", "rts"):
                rows.append(
                    (
                        name,
                        f"{variant} variant, {'live filter' if estimator == 'filter' else 'RTS (analyze)'}",
                        traj,
                        estimate(traj, variant, estimator),
                        after,
                    )
                )
    for name, what, traj, bit, after in rows:
        n, recall, false, period, true_period, first = score(traj, bit, after)
        ev = f"{first.kind} {first.severity} at {first.time:.1f} s" if first else "-"
        print(
            f"| {name} | {what} | {n} | {recall:.2f} | {100 * false:.0f} % | {period:.3f} s ({true_period:.3f} s, "
            f"{100 * (period / true_period - 1):+.1f} %) | {ev} |"
        )


def one_period_ssi(traj, period):
    n = int(round(period / (traj.t[1] - traj.t[0])))
    w = np.lib.stride_tricks.sliding_window_view(traj.truth.bit_speed, n)
    return traj.t[n - 1 :], (w.max(axis=1) - w.min(axis=1)) / (2 * np.maximum(w.mean(axis=1), 0.02))


def responses() -> None:
    """How soon the class follows a change of the true bit speed, in periods."""
    print()
    print(
        "| change | signal | period | severe left | after the last stop | clear | after the true one-period SSI < 0.5 |"
    )
    print("|---|---|---|---|---|---|---|")
    cases = [
        (
            "wob-step: 15 t -> 8 t at 20 s",
            dataclasses.replace(preset("wob-step"), noise=NOISE),
            100.0,
            20.0,
            "estimate",
        ),
        (
            "voltage set to 250 V at 30 s",
            dataclasses.replace(
                preset("voltage-step"), voltage=((0.0, 125.0), (30.0, 250.0)), duration=90.0, noise=NOISE
            ),
            100.0,
            30.0,
            "estimate",
        ),
        (
            "lab rig 20 V -> 30 V at 20 s",
            dataclasses.replace(preset("lab-rig"), voltage=((0.0, 20.0), (20.0, 30.0)), duration=30.0),
            1000.0,
            20.0,
            "measured",
        ),
    ]
    for label, sc, rate, change, source in cases:
        traj = simulate(sc, rate=rate)
        bit = measured(traj) if source == "measured" else estimate(traj, "current")
        res = detect(stamps(traj), bit, traj.surface_speed)
        period = float(np.median([c.period for c in res.cycles]))
        t, ssi = one_period_ssi(traj, period)
        stops = traj.t[traj.truth.stuck & (traj.t > change)]
        last_stop = stops.max() if stops.size else change
        quiet = t[(t > change) & (ssi < 0.5)].min()
        leave = next(e for e in res.events if e.time > change and e.severity != "severe")
        clear = next(e for e in res.events if e.kind == "clear")
        print(
            f"| {label} | {source} | {period:.2f} s | {leave.time:.1f} s ({leave.kind} {leave.severity}) | "
            f"{(leave.time - last_stop) / period:.1f} periods | {clear.time:.1f} s | "
            f"{(clear.time - quiet) / period:.1f} periods |"
        )


def timeline(res) -> list[tuple[str, str]]:
    """The severity timeline of a detection: its events' (kind, severity) in order."""
    return [(e.kind, e.severity) for e in res.events]


def torque_timelines() -> None:
    """Torque variant at 100 Hz (issue 17): recall, false share and the severity timeline of
    each smoother's estimate against the detection on the true bit speed."""
    print("| preset | estimate | recall | false | timeline as on the true bit speed | events (estimate / true) |")
    print("|---|---|---|---|---|---|")
    for name in ("voltage-step", "wob-step", "damping", "perturbed-wob", "deep-well"):
        traj = simulate(dataclasses.replace(preset(name), noise=NOISE), rate=100.0)
        after = 30.0 if name == "deep-well" else 5.0
        true = timeline(detect(stamps(traj), traj.truth.bit_speed, traj.surface_speed))
        for estimator in ("rts", "smoother", "auto"):
            bit = estimate(traj, "torque", estimator)
            _, recall, false, _, _, _ = score(traj, bit, after)
            got = timeline(detect(stamps(traj), bit, traj.surface_speed))
            ev = "; ".join(f"{k} {s}" for k, s in got)
            print(
                f"| {name} | {estimator} | {recall:.2f} | {100 * false:.0f} % | {'yes' if got == true else 'no'} | "
                f"{ev} / "
                f"{'; '.join(f'{k} {s}' for k, s in true)} |",
                flush=True,
            )


ONE_PERIOD = DetectorConfig(dwell_periods=0.5, judge_periods=0.5)  # the class judged over one period (before)


def levels(stats, grid):
    end = np.array([s.time for s in stats])
    start = end - np.array([s.duration for s in stats])
    lv = np.array([SEVERITY_LEVEL[s.severity] for s in stats])
    i = np.minimum(np.searchsorted(end, grid), end.size - 1)
    return np.where((start[i] <= grid) & (grid <= end[i]), lv[i], -1)


def chatter_row(label, t_ns, bit, truth, surface, end):
    """Events a minute after the onset and agreement with the class on the true bit speed, now and before."""
    cells = []
    for cfg in (None, ONE_PERIOD):
        res, ref = detect(t_ns, bit, surface, cfg), detect(t_ns, truth, surface, cfg)
        onset = res.events[0].time
        grid = np.arange(onset, end, 0.01)
        a, b = levels(res.stats, grid), levels(ref.stats, grid)
        ok = (a >= 0) & (b >= 0)
        rate = (len(res.events) - 1) / ((end - onset) / 60.0)
        cells.append(f"{len(res.events)} ({rate:.2f}/min), {100 * np.mean(a[ok] == b[ok]):.1f} %")
    print(f"| {label} | {cells[0]} | {cells[1]} |", flush=True)


def chatter() -> None:
    """On cycles that vary like a rig's: events and agreement, judged over several periods and over one."""
    print()
    print("| varying cycles | events (per minute after the onset), agreement with the true bit speed's class |", end="")
    print(" the same, class judged over one period |")
    print("|---|---|---|")
    lab = simulate(preset("lab-rig-varying"), rate=1000.0)
    chatter_row(
        "lab-rig-varying, measured 1 kHz", stamps(lab), measured(lab), lab.truth.bit_speed, lab.surface_speed, 120.0
    )
    fv = simulate(preset("field-varying"), rate=100.0)
    est = estimate(fv, "current")
    chatter_row("field-varying, live filter estimate", stamps(fv), est, fv.truth.bit_speed, fv.surface_speed, 300.0)
    for scale, (period, rate, speed, duration, noise) in {
        "lab": (0.39, 1000.0, 7.0, 120.0, 4 * RPM),
        "field": (4.0, 100.0, 10.0, 1200.0, 0.2),
    }.items():
        for seed in (1, 2, 3):
            t, b, _ = cycle_train(period, duration, rate, speed, seed=seed)
            noisy = b + np.random.default_rng(seed).normal(0.0, noise, b.size)
            t_ns = np.round(t * 1e9).astype(np.int64)
            label = f"cycle_train {scale} {period} s, seed {seed}"
            chatter_row(label, t_ns, noisy, b, np.full(t.size, speed), duration)


def onsets() -> None:
    """The first event against the first true stick phase after the bit first slipped, in periods (limit 3)."""
    print()
    print("| preset | signal | first true stick phase | first event | after it, in periods |")
    print("|---|---|---|---|---|")
    rows = [("lab-rig", 1000.0), ("lab-rig-varying", 1000.0)]
    rows += [(n, 100.0) for n in ("voltage-step", "wob-step", "damping", "perturbed-wob", "deep-well", "field-varying")]
    for name, rate in rows:
        lab = name.startswith("lab")
        traj = simulate(preset(name) if lab else dataclasses.replace(preset(name), noise=NOISE), rate=rate)
        bit = measured(traj) if lab else estimate(traj, "current")
        st, t = traj.truth.stuck, traj.t
        on = np.flatnonzero(st[1:] & ~st[:-1]) + 1
        on = on[on > np.argmax(~st)]  # after the bit first slipped: the wind-up from rest is no cycle
        first, period = t[on[0]], float(np.median(np.diff(t[on])))
        e = detect(stamps(traj), bit, traj.surface_speed).events[0]
        what = "measured" if lab else "current variant, live filter"
        row = (
            f"| {name} | {what} | {first:.1f} s | {e.kind} {e.severity} at {e.time:.1f} s | "
            f"{(e.time - first) / period:.1f} |"
        )
        print(row, flush=True)


if __name__ == "__main__":
    import sys

    if "--torque" in sys.argv:
        torque_timelines()
    else:
        main()
        responses()
        onsets()
        chatter()
