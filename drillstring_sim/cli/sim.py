"""``drillstring_sim``: the simulator, offline (``--output DIR``) or as a live ROS node."""

from __future__ import annotations

import argparse
import sys
import time

from drillstring_sim.cli.parser import scenario_help, tool_parser
from drillstring_sim.cli.run import run_cli
from drillstring_sim.errors import DrillstringError
from drillstring_sim.ros.process import spin_main, split_ros_args


def build_parser() -> argparse.ArgumentParser:
    ap = tool_parser(
        "drillstring_sim",
        "Simulate the drill string of the paper (eq. 11) with exact stick-slip. "
        "With --output DIR: write a rosbag2 (MCAP) bag as fast as possible, no ROS graph. "
        "Without: run the live simulator node (ROS arguments after --ros-args).",
        [
            "drillstring_sim --scenario wob-step --duration 60 --output bags/wob-step",
            "drillstring_sim --scenario voltage-step --ros-args -p publish_rate:=200",
        ],
    )
    ap.add_argument("--scenario", default="voltage-step", help=scenario_help())
    ap.add_argument("--duration", type=float, default=None, help="simulated seconds (default: the scenario's)")
    ap.add_argument("--rate", type=float, default=100.0, help="output sample rate, Hz (default 100)")
    ap.add_argument("--step", type=float, default=1e-3, help="internal event-search step, s (default 0.001)")
    ap.add_argument("--output", default=None, help="bag directory to write (offline mode)")
    ap.add_argument("--force", action="store_true", help="overwrite an existing output")
    ap.add_argument(
        "--real-time-factor",
        type=float,
        default=1.0,
        help="live node pacing: 2 = twice as fast, 0 = as fast as possible",
    )
    return ap


def run_offline(args: argparse.Namespace) -> int:
    from drillstring_sim.core.scenarios import simulate_chunks
    from drillstring_sim.io.config import load_scenario
    from drillstring_sim.io.sim_bag import write_trajectory

    if not (args.rate > 0 and args.rate <= 100_000):
        raise DrillstringError(f"--rate must be in (0, 100000] Hz, got {args.rate!r}")
    if not (args.step > 0 and args.step <= 0.1):
        raise DrillstringError(f"--step must be in (0, 0.1] s, got {args.step!r}")
    if args.duration is not None and not args.duration > 0:
        raise DrillstringError(f"--duration must be > 0 s, got {args.duration!r}")
    scenario = load_scenario(args.scenario)
    timing = {"sim": 0.0, "end": 0.0}

    def chunks():
        it = simulate_chunks(scenario, rate=args.rate, step=args.step, duration=args.duration, chunk=600.0)
        while True:
            t0 = time.perf_counter()
            try:
                piece = next(it)
            except StopIteration:
                return
            timing["sim"] += time.perf_counter() - t0
            timing["end"] = float(piece.t[-1])
            yield piece

    t0 = time.perf_counter()
    bag = write_trajectory(chunks(), args.output, force=args.force)
    total = time.perf_counter() - t0
    dur = timing["end"]
    print(
        f"{scenario.name}: {dur:.1f} s simulated in {timing['sim']:.2f} s ({dur / max(timing['sim'], 1e-9):.0f}x real "
        "time), "
        f"{sum(t.count for t in bag.topics.values())} messages written to {args.output} in "
        f"{total - timing['sim']:.2f} s"
    )
    return 0


def run_node(args: argparse.Namespace, rclpy_args: list[str]) -> int:
    """The live simulator node until it is stopped (or ``--duration`` is simulated)."""
    from drillstring_sim.ros.simulator_node import SimulatorNode

    def make():
        return [
            SimulatorNode(
                args.scenario,
                args.rate,
                args.step,
                args.duration or 0.0,
                args.real_time_factor,
                exit_when_done=True,
                own_process=True,
            )
        ]

    return spin_main("drillstring_sim", make, rclpy_args)


def _main(argv: list[str]) -> int:
    own, rclpy_args = split_ros_args("drillstring_sim", argv)  # imports rclpy only when there are ROS arguments
    args = build_parser().parse_args(own)
    if args.output is not None:
        return run_offline(args)
    return run_node(args, rclpy_args)


def main(argv: list[str] | None = None) -> int:
    return run_cli("drillstring_sim", _main, argv, interrupted=0)


if __name__ == "__main__":
    sys.exit(main())
