"""``drillstring_map``: stick-slip over surface speed (or voltage) × WOB, simulated exactly, in parallel.

With a long string's ``geometry:`` in ``--params`` (torque's travel time τ more than 2 % of the first natural
period, the rule of the estimators) each point runs on the distributed string (issue 23): a speed-controlled
top drive at each ``--surface-speed`` set point (``--drive stiff``, or ``soft``: the impedance-matched PI), or
the paper's DC motor at each ``--voltage``. ``--string lumped`` keeps the two-inertia model."""

from __future__ import annotations

import argparse
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from functools import partial
from pathlib import Path

from drillstring_sim.cli.parser import tool_parser
from drillstring_sim.cli.run import run_cli
from drillstring_sim.errors import ConfigError

EXAMPLE = "drillstring_map --voltage 100:260:30 --wob 5000:20000:20 --output out/map"


def _range(text: str) -> tuple[float, float, int]:
    try:
        lo, hi, n = text.split(":")
        lo, hi, n = float(lo), float(hi), int(n)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected LO:HI:N, got {text!r}") from None
    if n < 1 or not hi >= lo:
        raise argparse.ArgumentTypeError(f"expected LO <= HI and N >= 1, got {text!r}")
    return lo, hi, n


def build_parser() -> argparse.ArgumentParser:
    ap = tool_parser("drillstring_map", __doc__.split("\n\n")[0], EXAMPLE)
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--voltage", type=_range, metavar="LO:HI:N", help="DC drive voltages [V]")
    g.add_argument(
        "--surface-speed",
        type=_range,
        metavar="LO:HI:N",
        help="surface speeds [rad/s] (the voltage of steady rotation at each WOB)",
    )
    ap.add_argument("--wob", type=_range, required=True, metavar="LO:HI:N", help="weights on bit [kg]")
    ap.add_argument("--params", default=None, help="rig parameters YAML (default Table 1-2)")
    ap.add_argument(
        "--damping",
        type=float,
        nargs=2,
        default=None,
        metavar=("CT", "CB"),
        help="viscous damping top and bottom [N·m·s/rad]",
    )
    ap.add_argument(
        "--duration",
        type=float,
        default=None,
        help="simulated seconds per point; statistics from the second half (default 60; on the distributed "
        "string at least 12 first-mode periods)",
    )
    _string_options(ap)
    ap.add_argument(
        "--start",
        choices=("rest", "stick-slip", "both"),
        default="rest",
        help="each run from rest, or from stick-slip developed at the lowest voltage, or both (the system is "
        "bistable: both boundaries reported; default rest)",
    )
    ap.add_argument(
        "--at",
        type=float,
        nargs=2,
        default=None,
        metavar=("VOLTAGE", "WOB"),
        help="the operating point to mark [V, kg]",
    )
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="processes (default: one per core)")
    ap.add_argument("--output", required=True, help="directory for map.csv and map.png")
    ap.add_argument("--force", action="store_true", help="overwrite an existing output directory")
    return ap


def _string_options(ap: argparse.ArgumentParser) -> None:
    """The distributed string's options (module docstring)."""
    ap.add_argument(
        "--string",
        choices=("auto", "lumped", "distributed"),
        default="auto",
        help="the model: the two-inertia one, the distributed string of the params' geometry, or auto (distributed "
        "for a long string: τ > 2 %% of the first period; default)",
    )
    ap.add_argument(
        "--drive",
        choices=("stiff", "soft"),
        default="stiff",
        help="the distributed string's speed control with --surface-speed: stiff PI, or impedance-matched "
        "(default stiff)",
    )
    ap.add_argument("--elements", type=int, default=40, help="the distributed string's elements (default 40)")


def _main(argv: list[str]) -> int:
    from drillstring_sim.core.model import steady_slip_speed
    from drillstring_sim.core.stickslip_map import boundary, grid, voltage_for_speed
    from drillstring_sim.io.config import load_params
    from drillstring_sim.io.map_outputs import draw_map, write_map_csv

    args = build_parser().parse_args(argv)
    if args.duration is not None and not args.duration > 0:
        raise ConfigError(f"--duration must be > 0 s, got {args.duration!r}")
    params = load_params(args.params)
    scenario = _string_scenario(args, params)
    if scenario is not None:
        return _string_map(args, scenario)
    args.duration = args.duration or 60.0
    if args.damping:
        params = params.replace(Ct=args.damping[0], Cb=args.damping[1])
    out = _output_dir(args)
    wobs = grid(*args.wob)
    if args.voltage:
        cells = [(float(v), float(w)) for w in wobs for v in grid(*args.voltage)]
    else:
        cells = [
            (voltage_for_speed(params, float(s), float(w)), float(w)) for w in wobs for s in grid(*args.surface_speed)
        ]
    starts = ("rest", "stick-slip") if args.start == "both" else (args.start,)
    jobs = [(v, w, st) for st in starts for v, w in cells]
    pre = min(v for v, _ in cells)
    t0 = time.perf_counter()
    run = partial(_point, params, args.duration, pre)
    workers = max(1, min(args.workers, len(jobs)))
    # small chunks: a point costs 0.1-0.7 s (steady rotation is cheap, stick-slip is not), and large
    # chunks of a few whole WOB rows leave one core idle at the end while the other finishes its chunk
    with ProcessPoolExecutor(max_workers=workers) as pool:
        points = list(pool.map(run, jobs, chunksize=max(1, min(4, len(jobs) // (16 * workers)))))
    elapsed = time.perf_counter() - t0
    write_map_csv(points, out / "map.csv")
    at = None
    if args.at:
        at = (steady_slip_speed(params, args.at[0], args.at[1]), args.at[1])
    draw_map(points, out / "map.png", at)
    print(
        f"drillstring_map: {len(points)} runs of {args.duration:g} s ({args.start} start) in {elapsed:.1f} s on "
        f"{workers} workers"
    )
    for w in wobs:
        ends = []
        for st in starts:
            b = boundary(points, float(w), st)
            where = f"between {b[0]:.2f} V and {b[1]:.2f} V" if b else "not within the grid"
            ends.append(f"from {st} {where}" if len(starts) > 1 else where)
        print(f"  WOB {w / 1000:.1f} t: stick-slip ends {'; '.join(ends)}")
    print(f"  results in {out}/ (map.csv, map.png)")
    return 0


def _string_scenario(args: argparse.Namespace, params):
    """The distributed string the map runs on, or None for the two-inertia model (``--string``)."""
    from drillstring_sim.core.distributed import DcMotor, StringScenario, build_string, soft_control, stiff_control
    from drillstring_sim.core.distributed.string import LUMPED_SHARE, first_period, travel_time
    from drillstring_sim.io.config import load_geometry

    geometry = load_geometry(args.params) if args.params else None
    if args.string == "lumped":
        return None
    if geometry is None:
        if args.string == "distributed":
            raise ConfigError("--string distributed needs a geometry: block in --params")
        return None
    if args.string == "auto" and travel_time(geometry) <= LUMPED_SHARE * first_period(geometry):
        return None
    if args.start != "rest":
        raise ConfigError(f"--start {args.start}: the distributed string's map runs from rest only")
    if args.elements < 2:
        raise ConfigError(f"--elements must be >= 2, got {args.elements}")
    model = build_string(geometry, args.elements)
    if args.voltage:
        drive = DcMotor()
    else:
        drive = (soft_control if args.drive == "soft" else stiff_control)(model, ((0.0, 0.0),))
    return StringScenario("map", geometry, drive, params=params, elements=args.elements, duration=1.0)


def _string_map(args: argparse.Namespace, scenario) -> int:
    """The map on the distributed string: one run from rest per (setting, WOB), in parallel."""
    from drillstring_sim.core.distributed.string import first_period, travel_time
    from drillstring_sim.core.stickslip_map import boundary, grid
    from drillstring_sim.io.map_outputs import draw_map, write_map_csv

    g = scenario.geometry
    period = first_period(g)
    duration = args.duration or max(60.0, 12 * period)
    out = _output_dir(args)
    unit, settings = ("V", grid(*args.voltage)) if args.voltage else ("rad/s", grid(*args.surface_speed))
    wobs = grid(*args.wob)
    jobs = [(float(s), float(w)) for w in wobs for s in settings]
    t0 = time.perf_counter()
    workers = max(1, min(args.workers, len(jobs)))
    with ProcessPoolExecutor(max_workers=workers) as pool:
        points = list(pool.map(partial(_string_point, scenario, duration), jobs))
    elapsed = time.perf_counter() - t0
    write_map_csv(points, out / "map.csv")
    draw_map(points, out / "map.png", None, title=f"distributed string, {g.Lp + g.Lc:.0f} m, {scenario.drive.name}")
    print(
        f"drillstring_map: {len(points)} runs of {duration:.4g} s on the distributed string ({g.Lp:.0f} m of pipe, "
        f"τ {travel_time(g):.2f} s, first mode {period:.2f} s; {args.elements} elements, {scenario.drive.name}) in "
        f"{elapsed:.1f} s on {workers} workers"
    )
    for w in wobs:
        b = boundary(points, float(w))
        where = f"between {b[0]:.3g} {unit} and {b[1]:.3g} {unit}" if b else "not within the grid"
        print(f"  WOB {w / 1000:.1f} t: stick-slip ends {where}")
    print(f"  results in {out}/ (map.csv, map.png)")
    return 0


def _string_point(scenario, duration, job):
    from drillstring_sim.core.stickslip_map import simulate_string_point

    setting, wob = job
    return simulate_string_point(scenario, setting, wob, duration)


def _output_dir(args: argparse.Namespace) -> Path:
    out = Path(args.output)
    if out.exists() and any(out.iterdir()) and not args.force:
        raise ConfigError(f"{out}: output directory is not empty (use --force to overwrite)")
    out.mkdir(parents=True, exist_ok=True)
    return out


def _point(params, duration, pre, job):
    from drillstring_sim.core.stickslip_map import simulate_point

    v, w, start = job
    return simulate_point(params, v, w, duration, start, pre_voltage=pre)


def main(argv: list[str] | None = None) -> int:
    return run_cli("drillstring_map", _main, sys.argv[1:] if argv is None else argv)


if __name__ == "__main__":
    sys.exit(main())
