"""Robustness sweep of the DEFAULT analysis on rigs and logs it was not tuned on:

    python bench/robustness.py [--quick] [--sets a,b] [--cli]

Synthetic logs on parameter sets that are not presets, each analysed with drillstring_analyze's
defaults (``--estimator auto``, ``KalmanTuning.for_rig``, default detector) through the same core
objects ``io/pipeline.run_analysis`` chains (``Analyzer`` fed chunk by chunk, ``LogCredibility``
judging it), and, for comparison, with ``--estimator rts`` and ``--causal``:

* ``xS``: Table 1 scaled by S in every torque (S = 0.05, 0.3, 3, 20): Jt, Jb, Ct, Cb, k ×S; the
  bit's torques ×S (Rbit ×S, ε ×1/S: Ts ×S, Tc ×S); the motor K = n·Km ×a, voltage ×a and the
  current ×b = S/a (r, l ×a/b; σ(i) ×b), a = min(S, 5) (the simulator's voltage limit is
  1000 V). The speeds, the stick-slip and the noise relative to each signal are those of
  Table 1 at 125 V, 15 t: the bit-speed error should not depend on S, the Tob error ×S.
* ``soft-long``: a soft long string with a small motor (Jt 400, Jb 500, C 20, k 100, Km 2;
  45 V, 15 t): period ~20 s, stuck ~53 %.
* ``very-soft``: the same with Jb 2000, k 60: period ~43 s, stuck ~40 % (1-3 cycles in a log).
* ``stiff-lab``: a stiff short lab string (Jt 0.05, Jb 0.005, k 20, Km 0.2, n 2, 2 Ω, Rbit
  0.02 m; 8 V, 30 kg): period ~0.14 s, stuck ~10 %, Tob ~1 N·m (not resolved below ~50 Hz).
* ``no-stick``: Table 1 at 300 V (no stick-slip after the start); ``x0.3 no-stick``: the same ×0.3.
* ``long-stick``: Table 1 at 30 V (stuck ~86 %); ``stalled``: 0.5 V (the motor cannot break the
  bit free: stuck all the time, the top stalled).

Rates 5-200 Hz, noise none / 1x / 5x the default (σ(Ωt) 0.01 rad/s, σ(i) 0.1 A), durations
20-120 s, both variants (current: voltage + current; torque: the surface torque K·i only).
Per row: the estimator auto chose (stick share), RMS bit speed [rad/s] and Tob [N·m] after 5 s
for auto, RTS and the filter, detection recall / false share against the simulator's stuck
phases (after 5 s), ``estimate_credible``, auto's time (ms per simulated second, µs per sample),
and red flags (a traceback, a non-finite estimate on a used sample, samples skipped as implausible,
auto > 1.5x RTS or worse than the filter by > 10 %, credible but bit-speed error > 30 % of the RMS
of the true Ωb or not credible with < 10 %, > 10x the time per sample of the reference row: Table 1,
125 V, 15 t, 100 Hz, 60 s). ``--cli`` also runs the
drillstring_analyze CLI on a bag of a few rows and checks it reports the in-process RMS.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import subprocess
import sys
import tempfile
import time
import traceback
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from drillstring_observer.core.analysis import AnalysisConfig, Analyzer, Signals, chunks_of
from drillstring_observer.core.estimation.credibility import LogCredibility
from drillstring_observer.io.outputs import summary_dict
from drillstring_sim.core.params import DrillStringParams
from drillstring_sim.core.scenarios import Scenario, SensorNoise, simulate

NOISE = SensorNoise(0.01, 0.1)
T1 = DrillStringParams()


def scaled(s: float) -> tuple[DrillStringParams, float, float]:
    """(Table 1 with every torque ×s, voltage ×a, current ×b) for ``s`` (module docstring)."""
    a = min(s, 5.0)
    b = s / a
    p = T1.replace(
        Jt=T1.Jt * s,
        Jb=T1.Jb * s,
        Ct=T1.Ct * s,
        Cb=T1.Cb * s,
        k=T1.k * s,
        Rbit=T1.Rbit * s,
        epsilon=T1.epsilon / s,
        Km=T1.Km * a,
        r=T1.r * a / b,
        l=T1.l * a / b,
    )
    return p, a, b


@dataclasses.dataclass(frozen=True)
class RigSet:
    params: DrillStringParams
    voltage: float
    wob: float
    current_scale: float = 1.0  # σ(i) is multiplied by this (the scaled sets' current ×b)


def rig_sets() -> dict[str, RigSet]:
    sets = {}
    for s in (0.05, 0.3, 3.0, 20.0):
        p, a, b = scaled(s)
        sets[f"x{s:g}"] = RigSet(p, 125.0 * a, 15000.0, b)
    sets["soft-long"] = RigSet(T1.replace(Jt=400.0, Jb=500.0, Ct=20.0, Cb=20.0, k=100.0, Km=2.0), 45.0, 15000.0)
    sets["very-soft"] = RigSet(T1.replace(Jt=400.0, Jb=2000.0, Ct=20.0, Cb=20.0, k=60.0, Km=2.0), 45.0, 15000.0)
    sets["stiff-lab"] = RigSet(
        DrillStringParams(
            Jt=0.05,
            Jb=0.005,
            Ct=0.01,
            Cb=0.002,
            k=20.0,
            r=2.0,
            l=0.001,
            Km=0.2,
            n=2.0,
            epsilon=1e6,
            depth_of_cut=1e-4,
            mu_s=0.6,
            mu_d=0.35,
            Rbit=0.02,
        ),
        8.0,
        30.0,
    )
    sets["no-stick"] = RigSet(T1, 300.0, 15000.0)
    p, a, b = scaled(0.3)
    sets["x0.3 no-stick"] = RigSet(p, 300.0 * a, 15000.0, b)
    sets["long-stick"] = RigSet(T1, 30.0, 15000.0)
    sets["stalled"] = RigSet(T1, 0.5, 15000.0)
    return sets


# (rate Hz, noise ×default, duration s): every set gets all of these, both variants
FULL_CASES = [(r, 1.0, 60.0) for r in (5.0, 10.0, 20.0, 50.0, 100.0, 200.0)] + [
    (100.0, 0.0, 60.0),
    (100.0, 5.0, 60.0),
    (10.0, 0.0, 60.0),
    (10.0, 5.0, 60.0),
    (100.0, 1.0, 20.0),
    (20.0, 1.0, 120.0),
]
QUICK_CASES = [(10.0, 1.0, 40.0), (100.0, 1.0, 40.0), (100.0, 5.0, 40.0)]
QUICK_SETS = ("x0.05", "x20", "soft-long", "stiff-lab", "no-stick", "stalled")
REF_US = [0.0]  # µs per sample of auto on the reference (set by the sweep's first row)
REFERENCE = ("Table 1", RigSet(T1, 125.0, 15000.0), (100.0, 1.0, 60.0))  # the per-sample time of the 100 Hz default


def make_log(rig: RigSet, rate: float, noise: float, duration: float, seed: int = 1):
    sc = Scenario(
        name="robustness",
        duration=duration,
        voltage=((0.0, rig.voltage),),
        weight_on_bit=((0.0, rig.wob),),
        parameters=rig.params,
        seed=seed,
        noise=SensorNoise(NOISE.surface_speed * noise, NOISE.motor_current * noise * rig.current_scale),
    )
    return simulate(sc, rate=rate)


def signals(tr, variant: str) -> Signals:
    """The Signals a log reader hands out: current variant with voltage + current, torque variant
    with the surface torque only (K·i measured, as the simulator's bag publishes it)."""
    t_ns = np.round(tr.t * 1e9).astype(np.int64)
    common = dict(
        t_ns=t_ns, surface_speed=tr.surface_speed, bit_speed_true=tr.truth.bit_speed, torque_on_bit_true=tr.truth.tob
    )
    if variant == "current":
        return Signals(motor_current=tr.motor_current, motor_voltage=tr.truth.voltage, **common)
    return Signals(surface_torque=tr.motor_torque, **common)


def run_default(sig: Signals, params: DrillStringParams, estimator: str = "auto"):
    """(z, why a sample got no estimate (0: used), summary with the credibility verdict, detected
    phases, seconds) as run_analysis makes them."""
    t0 = time.perf_counter()
    an = Analyzer(params, AnalysisConfig(estimator=estimator))
    cred = LogCredibility(an)
    zs, why = [], []
    for part in [*map(an.feed, chunks_of(sig)), an.flush()]:
        cred.feed(part)
        if part is not None and part.z is not None:
            zs.append(part.z)
            why.append(part.reason)
    res = an.finish()
    res.summary.credibility = cred.verdict()
    summary = summary_dict(res.summary)
    z, reason = (np.concatenate(zs), np.concatenate(why)) if zs else (None, None)
    return z, reason, summary, res.detection.phases, time.perf_counter() - t0


def rms(tr, z) -> tuple[float, float]:
    if z is None:
        return math.nan, math.nan
    m = tr.t > 5.0
    with np.errstate(all="ignore"):
        return (
            float(np.sqrt(np.mean((z[m, 2] - tr.truth.bit_speed[m]) ** 2))),
            float(np.sqrt(np.mean((z[m, -1] - tr.truth.tob[m]) ** 2))),
        )


def true_phases(tr) -> list[tuple[float, float]]:
    st, t = tr.truth.stuck, tr.t
    on = list(np.flatnonzero(st & ~np.r_[False, st[:-1]]))
    off = list(np.flatnonzero(~st & np.r_[False, st[:-1]]))
    return [(t[a], t[next((b for b in off if b > a), t.size - 1)]) for a in on]


def detection_score(tr, phases, after: float = 5.0) -> tuple[int, float, float]:
    """(true stick phases after 5 s, recall, false share of the detected ones)."""
    every = true_phases(tr)
    if tr.truth.stuck[0] and tr.truth.stuck.all():
        every = [(tr.t[0], tr.t[-1])]
    truth = [(a, b) for a, b in every if b > after]
    det = [(a, b) for a, b in phases if b > after]
    hit = sum(any(a < e and c < b for c, e in det) for a, b in truth)
    false = sum(not any(a < e and c < b for a, b in every) for c, e in det)
    return len(truth), (hit / len(truth) if truth else math.nan), (false / len(det) if det else 0.0)


def one_row(name: str, rig: RigSet, case, variant: str, tr) -> dict:
    rate, noise, duration = case
    row = {
        "set": name,
        "rate": rate,
        "noise": noise,
        "duration": duration,
        "variant": variant,
        "true_stuck": float(tr.truth.stuck[tr.t > 5.0].mean()),
        "flags": [],
    }
    sig = signals(tr, variant)
    for est in ("auto", "rts", "filter"):
        try:
            z, reason, summary, phases, secs = run_default(sig, rig.params, est)
        except Exception as err:  # a traceback is a red flag, recorded and the sweep goes on
            row["flags"].append(f"{est}: {type(err).__name__}: {err}")
            row[est] = None
            traceback.print_exc()
            continue
        obs = summary["observer"]
        used = reason == 0 if z is not None else None
        finite = z is not None and bool(np.isfinite(z[used]).all())  # skipped samples are NaN rows by design
        row[est] = {
            "rms": rms(tr, z),
            "finite": finite,
            "estimated": obs["estimated"],
            "share": obs.get("stick_share"),
            "credible": summary.get("estimate_credible"),
            "us_per_sample": 1e6 * secs / tr.t.size,
            "ms_per_s": 1e3 * secs / duration,
            "skipped": obs.get("samples_skipped", {}),
            "reason": obs.get("reason") or summary.get("credibility", {}).get("reason"),
        }
        if est == "auto":
            row["detection"] = detection_score(tr, phases)
            if row[est]["skipped"]:
                row["flags"].append(f"skipped {row[est]['skipped']}")
        if obs["estimated"] and not finite:
            row["flags"].append(f"{est}: non-finite estimate on a used sample")
    flag(row, tr)
    return row


def flag(row: dict, tr) -> None:
    a, r, f = row.get("auto"), row.get("rts"), row.get("filter")
    if not (a and r and f and a["estimated"]):
        return
    ea, er, ef = a["rms"][0], r["rms"][0], f["rms"][0]
    if ea > 1.5 * er:
        row["flags"].append(f"auto {ea:.3g} > 1.5x RTS {er:.3g}")
    if ea > 1.1 * ef:
        row["flags"].append(f"auto {ea:.3g} worse than the filter {ef:.3g}")
    scale = float(np.sqrt(np.mean(tr.truth.bit_speed[tr.t > 5.0] ** 2)))  # RMS of the true bit speed
    rel = ea / scale if scale > 0 else math.nan
    if a["credible"] is True and rel > 0.3:
        row["flags"].append(f"credible but bit-speed error {100 * rel:.0f} % of RMS Ωb")
    if a["credible"] is False and rel < 0.1:
        row["flags"].append(f"not credible but bit-speed error {100 * rel:.0f} % of RMS Ωb")
    if a["us_per_sample"] > 10 * REF_US[0] > 0:
        row["flags"].append(f"{a['us_per_sample'] / REF_US[0]:.0f}x the reference's time per sample")


def fmt_row(row: dict) -> str:
    def cell(e):
        if row.get(e) is None:
            return "error"
        if not row[e]["estimated"]:
            return "none"
        b, q = row[e]["rms"]
        return f"{b:.3f}, {q:.3g}"

    a = row.get("auto") or {}
    share = a.get("share")
    n, rec, false = row.get("detection", (0, math.nan, math.nan))
    det = f"{n}: {rec:.2f} / {false:.2f}" if n else f"0 / {false:.2f}"
    cred = {True: "yes", False: "no", None: "-"}[a.get("credible")]
    return (
        f"| {row['set']} | {row['variant']} {row['rate']:g} Hz, {row['noise']:g}x, {row['duration']:g} s | "
        f"{100 * row['true_stuck']:.0f} % | "
        f"{'-' if share is None else f'{100 * share:.0f} %'} | {cell('auto')} | {cell('rts')} | {cell('filter')} | "
        f"{det} | {cred} | "
        f"{a.get('ms_per_s', math.nan):.1f}, {a.get('us_per_sample', math.nan):.0f} | {'; '.join(row['flags'])} |"
    )


HEADER = (
    "| set | case | true stuck | auto: stick share | auto: Ωb, Tob RMS | RTS | filter | detection: phases: recall / "
    "false | "
    "credible | auto: ms per simulated s, µs per sample | red flags |\n|---|---|---|---|---|---|---|---|---|---|---|"
)


def compact(rows: list[dict]) -> None:
    """One line per set and variant: the 100 Hz and 10 Hz rows at the default noise, the worst
    auto / RTS ratio, the credible verdicts, detection recall at 100 Hz and the red-flag count."""
    print(
        "\n| set | variant | 100 Hz 1x: auto / RTS / filter Ωb RMS | 10 Hz 1x: auto / RTS / filter | worst auto / RTS "
        "(case) | "
        "credible | recall at 100 Hz 1x | max ms per simulated s | rows flagged "
        "|\n|---|---|---|---|---|---|---|---|---|"
    )
    groups: dict[tuple[str, str], list[dict]] = {}
    for r in rows:
        groups.setdefault((r["set"], r["variant"]), []).append(r)
    for (name, variant), rs in groups.items():
        ok = [r for r in rs if r.get("auto") and r["auto"]["estimated"] and r.get("rts")]

        def at(rate, rs=rs):
            r = next(
                (r for r in rs if r["rate"] == rate and r["noise"] == 1.0 and r.get("auto") and r["auto"]["estimated"]),
                None,
            )
            return "-" if r is None else " / ".join(f"{r[e]['rms'][0]:.3f}" for e in ("auto", "rts", "filter"))

        worst = max(ok, key=lambda r: r["auto"]["rms"][0] / max(r["rts"]["rms"][0], 1e-12), default=None)
        wtxt = (
            "-"
            if worst is None
            else (
                f"{worst['auto']['rms'][0] / max(worst['rts']['rms'][0], 1e-12):.2f} "
                f"({worst['rate']:g} Hz, {worst['noise']:g}x, {worst['duration']:g} s)"
            )
        )
        cred = sum(r["auto"]["credible"] is True for r in ok)
        rec = next((r["detection"] for r in rs if r["rate"] == 100.0 and r["noise"] == 1.0 and "detection" in r), None)
        rtxt = "-" if rec is None or not rec[0] else f"{rec[1]:.2f} of {rec[0]}"
        slow = max((r["auto"]["ms_per_s"] for r in ok), default=math.nan)
        print(
            f"| {name} | {variant} | {at(100.0)} | {at(10.0)} | {wtxt} | {cred} of {len(ok)} | {rtxt} | {slow:.0f} | "
            f"{sum(bool(r['flags']) for r in rs)} of {len(rs)} |"
        )


def sweep(names, cases) -> list[dict]:
    sets = rig_sets()
    rows = []
    print(HEADER, flush=True)
    for name, rig, case in [(REFERENCE[0], REFERENCE[1], REFERENCE[2])] + [
        (n, sets[n], c) for n in names for c in cases
    ]:
        try:
            tr = make_log(rig, *case)
        except Exception as err:  # the simulator cannot make this combination
            print(f"| {name} | {case} | simulator: {type(err).__name__}: {err} |", flush=True)
            continue
        for variant in ("current", "torque"):
            row = one_row(name, rig, case, variant, tr)
            rows.append(row)
            if name == REFERENCE[0] and variant == "current" and row.get("auto"):
                REF_US[0] = row["auto"]["us_per_sample"]
            print(fmt_row(row), flush=True)
    return rows


def cli_check(names) -> None:
    """drillstring_analyze on a bag of each set (100 Hz, 1x noise, 30 s) with --params: the summary's
    estimation error against the in-process run of the same log."""
    import yaml

    from drillstring_sim.io.sim_bag import write_trajectory

    sets = rig_sets()
    with tempfile.TemporaryDirectory() as tmp:
        for name in names:
            rig = sets[name]
            tr = make_log(rig, 100.0, 1.0, 30.0)
            bag, par, out = Path(tmp) / f"{name}-bag", Path(tmp) / f"{name}.yaml", Path(tmp) / f"{name}.out"
            write_trajectory(tr, bag)
            par.write_text(yaml.safe_dump(rig.params.as_dict()))
            cmd = [
                sys.executable,
                "-m",
                "drillstring_observer.cli.analyze",
                str(bag),
                "--params",
                str(par),
                "--output",
                str(out),
                "--quiet",
                "--no-figure",
            ]
            r = subprocess.run(
                cmd, cwd=ROOT, capture_output=True, text=True, env={"PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"}
            )
            import json

            got = (
                json.loads((out / "summary.json").read_text())["estimation_error"]
                if r.returncode == 0
                else r.stderr[-300:]
            )
            mine = run_default(signals(tr, "current"), rig.params)[2]["estimation_error"]
            print(f"CLI {name}: exit {r.returncode}; CLI {got}; in-process {mine}", flush=True)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument(
        "--quick", action="store_true", help=f"sets {', '.join(QUICK_SETS)} at {QUICK_CASES} (rate, noise, s) only"
    )
    ap.add_argument("--sets", default=None, help=f"comma list of sets (default all: {', '.join(rig_sets())})")
    ap.add_argument("--cli", action="store_true", help="also check the CLI against the in-process run on a few sets")
    args = ap.parse_args(argv)
    names = args.sets.split(",") if args.sets else (QUICK_SETS if args.quick else tuple(rig_sets()))
    unknown = set(names) - set(rig_sets())
    if unknown:
        raise SystemExit(f"--sets: unknown {', '.join(sorted(unknown))}; sets: {', '.join(rig_sets())}")
    t0 = time.perf_counter()
    rows = sweep(names, QUICK_CASES if args.quick else FULL_CASES)
    flagged = [r for r in rows if r["flags"]]
    compact(rows)
    print(f"\n{len(rows)} rows, {len(flagged)} with red flags, {time.perf_counter() - t0:.0f} s")
    if args.cli:
        cli_check(("x0.05", "x20", "stiff-lab"))


if __name__ == "__main__":
    main()
