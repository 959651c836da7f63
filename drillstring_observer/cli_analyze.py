"""``drillstring_analyze LOG --output DIR``: batch observer and detector over a log."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from drillstring_sim.config import load_params

from .analysis import analyze
from .bagio import load_map, read_signals
from .cli_common import add_observer_args, analysis_config, prepare_output, run_cli
from .report import write_estimates_csv, write_events_csv, write_phases_csv, write_report_png, write_results_mcap, write_summary


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="drillstring_analyze",
        description="Estimate bit speed and torque-on-bit from a log's surface signals and report stick-slip.",
    )
    ap.add_argument("log", help="bag directory, .mcap, .db3 or ROS 1 .bag")
    ap.add_argument("--output", required=True, help="directory for the results")
    ap.add_argument("--map", default=None, help="field map YAML: where each signal is in the log")
    ap.add_argument("--csv", action="store_true", help="also write estimates.csv (every sample)")
    ap.add_argument("--no-figure", action="store_true", help="skip report.png")
    ap.add_argument("--force", action="store_true", help="overwrite files in an existing output directory")
    ap.add_argument("--quiet", action="store_true")
    add_observer_args(ap)
    return ap


def _progress(done: int, total: int) -> None:
    if total >= 200_000 and sys.stderr.isatty():
        print(f"\r  reading {done}/{total} messages ({100 * done / total:.0f} %)", end="" if done < total else "\n", file=sys.stderr, flush=True)
    elif total >= 200_000 and done == total:
        print(f"  read {total} messages", file=sys.stderr)


def print_events(res, out=sys.stdout) -> None:
    ev = res.detection.events
    if not ev:
        print("  no stick-slip events", file=out)
        return
    t0 = float(res.signals.t[0]) if res.signals.t.size and res.signals.t[0] > 1e6 else 0.0
    if t0:
        print(f"  times from the log start ({t0:.3f} s since the epoch):", file=out)
    print(f"  {'time [s]':>9}  {'event':<6} {'severity':<8} {'SSI':>5} {'period [s]':>10} {'bit speed min..max [rad/s]':>27}", file=out)
    for e in ev:
        period = "-" if e.period != e.period else f"{e.period:.2f}"
        print(f"  {e.time - t0:9.1f}  {e.kind:<6} {e.severity:<8} {e.ssi:5.2f} {period:>10} {e.min_bit_speed:12.2f} .. {e.max_bit_speed:<6.2f}", file=out)


def _main(argv) -> int:
    args = build_parser().parse_args(argv)
    params = load_params(args.params)
    fmap = load_map(args.map)
    out = prepare_output(args.output, args.force)
    t0 = time.perf_counter()
    progress = None if args.quiet else _progress
    sig, stats = read_signals(Path(args.log), fmap, progress=progress)
    t1 = time.perf_counter()
    res = analyze(sig, params, analysis_config(args))
    t2 = time.perf_counter()
    res.summary["source"] = {"log": str(args.log), "messages": stats["messages"], "skipped_messages": stats["skipped_messages"]}
    res.summary["timing_s"] = {"read": round(t1 - t0, 3), **res.summary.get("timing_s", {}), "analyze": round(t2 - t1, 3)}
    if "salvaged" in stats:
        res.summary["source"]["salvaged"] = stats["salvaged"]
    n_results = write_results_mcap(res, out / "results.mcap")
    write_events_csv(res, out / "events.csv")
    write_phases_csv(res, out / "stick_phases.csv")
    if args.csv:
        write_estimates_csv(res, out / "estimates.csv")
    t3 = time.perf_counter()
    if not args.no_figure:
        write_report_png(res, out / "report.png", title=f"{Path(args.log).name}")
    t4 = time.perf_counter()
    res.summary["timing_s"].update({"write": round(t3 - t2, 3), "figure": round(t4 - t3, 3)})
    write_summary(res, out / "summary.json")
    if not args.quiet:
        s = res.summary
        obs = s["observer"]
        how = f"observer {obs['design']} ({obs['variant']})" if obs["estimated"] else f"no observer estimate: {obs['reason']}"
        print(f"{args.log}: {s['duration_s']:.1f} s at {s['sample_rate_hz'] or 0:.0f} Hz, {how}; "
              f"{s['stick_slip']['stick_phases']} stick phases, detector on {s['detector_input']} bit speed")
        if "estimation_error" in s:
            e = s["estimation_error"]
            print(f"  estimation error vs truth (after {e['after_s']:g} s): bit speed {e['bit_speed_rms']:.3f} rad/s RMS, "
                  f"torque-on-bit {e['torque_on_bit_rms']:.0f} N·m RMS")
        print_events(res)
        if "salvaged" in stats:
            print(f"  the log was cut short; read what was readable: {stats['salvaged']}")
        print(f"  results in {out}/ (summary.json, events.csv, stick_phases.csv{', results.mcap' if n_results else ''}"
              f"{', estimates.csv' if args.csv else ''}"
              f"{', report.png' if not args.no_figure else ''}) in {time.perf_counter() - t0:.2f} s")
    return 0


def main(argv: list[str] | None = None) -> int:
    return run_cli("drillstring_analyze", _main, sys.argv[1:] if argv is None else argv)


if __name__ == "__main__":
    sys.exit(main())
