"""``drillstring_analyze LOG --output DIR``: batch observer and detector over a log."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from drillstring_observer.cli.common import add_detector_args, add_observer_args, analysis_config, run_cli
from drillstring_observer.io.logs import load_map
from drillstring_observer.io.outputs import (
    DECIMATED,
    RESULTS_MODES,
    credibility_warning,
    estimation_line,
    headline,
    indicator_lines,
    print_events,
    rig_line,
    staged_output,
)
from drillstring_observer.io.pipeline import LogAnalysis, PerSample, analyze_log
from drillstring_observer.io.units import UNIT_SYSTEMS, OutputUnits
from drillstring_sim.cli.parser import tool_parser
from drillstring_sim.io.config import load_params


def build_parser() -> argparse.ArgumentParser:
    ap = tool_parser(
        "drillstring_analyze",
        "Estimate bit speed and torque-on-bit from a log's surface signals and report stick-slip.",
        [
            "drillstring_analyze bags/voltage-step --output out/voltage-step --csv",
            "drillstring_analyze bags/rig_export.csv --map config/map_csv.yaml --units field --output out/rig",
        ],
    )
    ap.add_argument(
        "log",
        nargs="+",
        help="bag directory, .mcap, .db3, ROS 1 .bag, or a rig export: CSV, WITSML 1.4.1.1 (file or folder), "
        "LAS 2.0; several files (a WITSML log's numbered files, CSVs that continue one another) are one log",
    )
    ap.add_argument("--output", required=True, help="directory for the results")
    ap.add_argument("--map", default=None, help="field map YAML: where each signal is in the log")
    ap.add_argument("--csv", action="store_true", help="also write estimates.csv (every sample)")
    ap.add_argument(
        "--results-mcap",
        choices=RESULTS_MODES,
        default=DECIMATED,
        help="results.mcap, for Foxglove: decimated, the estimates at 10 Hz (every event and indicator); full, "
        "every sample (an hour of 100 Hz log: 720 000 messages); none, no file (default: decimated)",
    )
    ap.add_argument(
        "--no-parquet", action="store_true", help="skip estimates.parquet (every sample's estimate, columnar, SI)"
    )
    ap.add_argument("--no-figure", action="store_true", help="skip report.png")
    ap.add_argument("--force", action="store_true", help="replace an earlier result in the output directory, whole")
    ap.add_argument("--quiet", action="store_true", help="no console report (the files are written all the same)")
    ap.add_argument(
        "--units",
        choices=UNIT_SYSTEMS,
        default="si",
        help="units of the console, CSVs and figure: si (rad/s, N·m, kg) or field (rpm, kN·m, t, UTC time of day); "
        "summary.json stays SI (default: si)",
    )
    add_observer_args(ap)
    add_detector_args(ap)
    return ap


def _progress(done: int, total: int) -> None:
    if total >= 200_000 and sys.stderr.isatty():
        print(
            f"\r  reading {done}/{total} messages ({100 * done / total:.0f} %)",
            end="" if done < total else "\n",
            file=sys.stderr,
            flush=True,
        )
    elif total >= 200_000 and done == total:
        print(f"  read {total} messages", file=sys.stderr)


def _main(argv) -> int:
    args = build_parser().parse_args(argv)
    params = load_params(args.params)
    fmap = load_map(args.map)
    t0 = time.perf_counter()
    units = OutputUnits(args.units)
    log = args.log[0] if len(args.log) == 1 else tuple(args.log)
    inputs = tuple(Path(p) for p in (*args.log, args.map, args.params) if p)
    with staged_output(args.output, args.force, keep=inputs) as tmp:  # moved into place only when complete
        progress = None if args.quiet else _progress
        want = PerSample(args.results_mcap, not args.no_parquet)
        done = analyze_log(
            log, tmp, params, analysis_config(args), fmap, args.csv, not args.no_figure, progress, units, want=want
        )
    res = done.result
    for w in done.stats.warnings:  # even with --quiet: a unit the analysis assumed is worth a line
        print(f"drillstring_analyze: warning: {w}", file=sys.stderr)
    if not args.quiet:
        _report(args, done, units, t0)
    warning = credibility_warning(res.summary)
    if warning:  # the outputs are written and the exit code stays 0, but not silently
        print(warning, file=sys.stderr)
    return 0


def _report(args, done: LogAnalysis, units: OutputUnits, t0: float) -> None:
    res = done.result
    print(headline(res, " ".join(args.log), units))
    line = estimation_line(res.summary, units)
    if line:
        print(line)
    print_events(res, t0=done.t_start, units=units)
    rig = rig_line(res.summary)
    if rig:
        print(rig)
    for ind in indicator_lines(res.summary):
        print(ind)
    if done.stats.salvaged is not None:
        print(f"  the log was damaged or cut short; read what was readable: {done.stats.salvaged}")
    print(
        f"  results in {Path(args.output)}/ (summary.json, events.csv, "
        f"stick_phases.csv{', indicators.csv' if res.indicators is not None else ''}"
        f"{', results.mcap' if done.results_mcap_messages else ''}"
        f"{', estimates.parquet' if (Path(args.output) / 'estimates.parquet').exists() else ''}"
        f"{', estimates.csv' if args.csv else ''}"
        f"{', report.png' if not args.no_figure else ''}) in {time.perf_counter() - t0:.2f} s"
    )


def main(argv: list[str] | None = None) -> int:
    return run_cli("drillstring_analyze", _main, sys.argv[1:] if argv is None else argv)


if __name__ == "__main__":
    sys.exit(main())
