"""The logs rigs keep (issue 25): stick-slip from EDR-like surface logs, `python bench/lowrate.py`.

Every well of ``bags.edr_logs.wells()`` (1-7 km of 5" pipe over 200 m of 9" collars, stick-slip periods 3-20 s,
a speed set point stepping between stick-slip and smooth drilling, WOB wandering ±15 %, sensor noise) simulated
at 100 Hz, then kept as a recorder would (``KINDS``: raw samples at 1 Hz or every 3 s, 1 s or 3 s averages, or
MIN/MAX/AVG per 1 s or 3 s) and analysed through ``drillstring_observer.core.analysis.analyze`` with the string's
geometry (the params file's) and the log's bit depth: the surface indicators (``core.lowrate``).

Truth, per indicator window (the same start and end), from the 100 Hz bit speed: the class ``severe`` where the bit
stops in the window (the simulator's stuck flag), else ``mild`` from SSI 0.5, else ``none``; the SSI
(max − min) / (2·mean). Scored over the windows counted (rotating on bottom) after the first 30 s (the start from
rest is not stick-slip): the class right (share of windows; target ≥ 85 % at 1 Hz, ≥ 80 % at 0.33 Hz with
MIN/MAX), the stopping windows found ``severe`` (recall), and where the bit does not stop and oscillates (true SSI
≥ 0.1) the share of windows whose estimated SSI is within ±25 % (and the median relative error). A last row
concatenates three depths of one well (1.5, 2.5, 3.5 km) into one log whose bit depth grows.
``--quick``: 3 wells, 300 s. ``--output FILE``: the markdown table there too. ``--cache DIR``: keep the simulations.
``--rates``: instead, the bit-speed estimate's RMS error (in % of the mean surface speed) of the analysis' default
estimator on raw samples of the first three wells (300 s) at 20 Hz to one every 3 s, beside the samples a
torsional period each rate gives: the measurement behind the analysis' 8 samples a period
(``analyzer.MODE_SAMPLES``).
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from bags.edr_logs import KINDS, Edr, Well, concat, simulate, to_edr, wells
from drillstring_observer.core.analysis import AnalysisConfig, Signals, analyze
from drillstring_observer.core.lowrate import CLASSES, UNCLASSIFIED
from drillstring_sim.core.params import from_geometry

SETTLE = 30.0  # s: the start from rest is left out
OSCILLATING = 0.1  # true SSI from which the ±25 % figure is scored


def truth(rows, t: np.ndarray, bit: np.ndarray, stuck: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per window the true class (CLASSES index) and SSI from the 100 Hz bit speed."""
    cls, ssi = np.full(len(rows), UNCLASSIFIED, np.int8), np.full(len(rows), np.nan)
    for i in range(len(rows)):
        m = (t >= rows.start_ns[i] * 1e-9) & (t < rows.end_ns[i] * 1e-9)
        if not m.any():
            continue
        b = bit[m]
        ssi[i] = (b.max() - b.min()) / (2.0 * max(b.mean(), 1e-9))
        cls[i] = 2 if stuck[m].any() else (1 if ssi[i] >= 0.5 else 0)
    return cls, ssi


def score(edr: Edr, well: Well, t: np.ndarray, bit: np.ndarray, stuck: np.ndarray) -> dict:
    g = well.geometry
    cfg = AnalysisConfig(geometry=g)
    cfg = dataclasses.replace(
        cfg, indicators=dataclasses.replace(cfg.indicators, torque_average_s=edr.average, speed_average_s=edr.average)
    )
    res = analyze(edr.signals(), from_geometry(g), cfg)
    rows = res.indicators
    assert rows is not None
    tc, ts = truth(rows, t, bit, stuck)
    use = rows.on_bottom & (rows.start_ns * 1e-9 >= t[0] + SETTLE) & (tc != UNCLASSIFIED)
    right = rows.cls[use] == tc[use]
    stops = use & (tc == 2)
    osc = use & (tc != 2) & (ts >= OSCILLATING)
    rel = np.abs(rows.bit_ssi[osc] - ts[osc]) / ts[osc]
    ind = res.summary.indicators
    return {
        "windows": int(use.sum()),
        "window_s": ind.window_s if ind else float("nan"),
        "class_right": float(right.mean()) if right.size else float("nan"),
        "stop_recall": float(np.mean(rows.cls[stops] == 2)) if stops.any() else float("nan"),
        "osc_windows": int(osc.sum()),
        "within25": float(np.mean(rel <= 0.25)) if rel.size else float("nan"),
        "median_rel": float(np.median(rel)) if rel.size else float("nan"),
        "true_shares": {c: float(np.mean(tc[use] == k)) for k, c in enumerate(CLASSES)} if use.any() else {},
        "lower_bound": int((rows.lower_bound & use).sum()),
    }


def growing(cache: Path | None, quick: bool) -> tuple[Well, list[Edr], list]:
    """One well drilled at 1.5, 2.5 and 3.5 km: the logs one after the other, the depth growing."""
    dur = 200.0 if quick else 300.0
    parts = [Well(f"grow-{L:.0f}", L, ((0.0, 2.0), (dur / 2, 6.0)), duration=dur) for L in (1300.0, 2300.0, 3300.0)]
    logs = [simulate(w, cache) for w in parts]
    return parts[-1], logs, parts


def run(quick: bool, cache: Path | None) -> list[tuple[str, str, dict]]:
    out = []
    chosen = wells()[1:4] if quick else wells()
    for w in chosen:
        t0 = time.perf_counter()
        log = simulate(w, cache, 300.0 if quick else None)
        print(f"# {w.name}: simulated {log.t[-1]:.0f} s in {time.perf_counter() - t0:.0f} s", file=sys.stderr)
        for kind in KINDS:
            out.append((w.name, kind, score(to_edr(log, kind, w.depth), w, log.t, log.bit_speed, log.stuck)))
    deepest, logs, parts = growing(cache, quick)
    for kind in ("raw-1hz", "mma-3s"):
        edr = concat([to_edr(lg, kind, p.depth) for lg, p in zip(logs, parts, strict=True)])
        dt = logs[0].t[1] - logs[0].t[0]
        t = np.concatenate([lg.t + k * (logs[0].t[-1] + dt) for k, lg in enumerate(logs)])
        bit, stuck = np.concatenate([lg.bit_speed for lg in logs]), np.concatenate([lg.stuck for lg in logs])
        out.append(("grow 1.5-3.5 km", kind, score(edr, deepest, t, bit, stuck)))
    return out


RATES = (0.05, 0.1, 0.2, 0.5, 1.0, 3.0)  # s between samples


def rates(cache: Path | None) -> str:
    """The estimate's error per sample interval, the observer forced to run (``resolution`` would refuse the
    slow ones): what the rule is measured from."""
    from drillstring_observer.core.analysis import analyzer

    lines = ["| well | torsional period [s] | " + " | ".join(f"{dt:g} s" for dt in RATES) + " |"]
    lines.append("|---" * (len(RATES) + 2) + "|")
    keep = analyzer.MODE_SAMPLES
    analyzer.MODE_SAMPLES = 1  # measure below the rule too
    try:
        for w in wells()[1:4]:
            log = simulate(w, cache, 300.0)
            p = analyzer.torsional_period(from_geometry(w.geometry))
            cells = []
            for dt in RATES:
                i = np.arange(int(round(dt * log.rate)), log.t.size, int(round(dt * log.rate)))
                sig = Signals(
                    t_ns=np.round(log.t[i] * 1e9).astype(np.int64),
                    surface_speed=log.surface_speed_measured[i],
                    surface_torque=log.drive_torque_measured[i],
                    weight_on_bit=log.wob[i] * 9.80665,
                    bit_speed_true=log.bit_speed[i],
                )
                s = analyze(sig, from_geometry(w.geometry), AnalysisConfig(geometry=w.geometry)).summary
                err = s.estimation_error.bit_speed_rms if s.estimation_error else None
                mean = float(np.mean(log.surface_speed_measured))
                cells.append("-" if err is None else f"{100 * err / mean:.0f} % ({p / dt:.0f})")
            lines.append(f"| {w.name} | {p:.3g} | " + " | ".join(cells) + " |")
    finally:
        analyzer.MODE_SAMPLES = keep
    return "\n".join(lines) + "\n\n(in brackets: samples a torsional period)\n"


def table(rows: list[tuple[str, str, dict]]) -> str:
    lines = [
        "| well | log kept | window [s] | windows | class right | stops found | SSI within ±25 % (oscillating) | "
        "median error | true none/mild/severe | flagged lower bound |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name, kind, r in rows:
        sh = r["true_shares"]
        shares = "/".join(f"{100 * sh.get(c, 0):.0f}" for c in CLASSES) if sh else ""
        lines.append(
            f"| {name} | {kind} | {r['window_s']:.3g} | {r['windows']} | {100 * r['class_right']:.0f} % | "
            f"{100 * r['stop_recall']:.0f} % | {100 * r['within25']:.0f} % of {r['osc_windows']} | "
            f"{100 * r['median_rel']:.0f} % | {shares} | {r['lower_bound']} |"
        )
    return "\n".join(lines)


def totals(rows: list[tuple[str, str, dict]]) -> str:
    """The class right over all wells per kind of log (window-weighted)."""
    acc: dict[str, list[int]] = {}
    for _, kind, r in rows:
        a = acc.setdefault(kind, [0, 0])
        a[0] += round(r["class_right"] * r["windows"]) if r["windows"] else 0
        a[1] += r["windows"]
    return "; ".join(f"{k}: {100 * a[0] / a[1]:.0f} % of {a[1]}" for k, a in acc.items() if a[1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--output", type=Path)
    ap.add_argument("--cache", type=Path)
    ap.add_argument("--rates", action="store_true")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    if args.rates:
        text = rates(args.cache)
        print(text)
        if args.output:
            args.output.write_text(text)
        return 0
    rows = run(args.quick, args.cache)
    text = table(rows) + "\n\nClass right over all wells: " + totals(rows) + "\n"
    print(text)
    print(f"# {time.perf_counter() - t0:.0f} s", file=sys.stderr)
    if args.output:
        args.output.write_text(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
