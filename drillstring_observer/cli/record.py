"""``drillstring_record``: record drillstring topics to a rosbag2 (MCAP) bag directory
(the ``drillstring_recorder`` node), or repair a bag cut short."""

from __future__ import annotations

import argparse
import sys
import time

from drillstring_sim.cli.parser import tool_parser
from drillstring_sim.cli.run import run_cli
from drillstring_sim.errors import ConfigError, DrillstringError
from drillstring_sim.ros.process import spin_main, split_ros_args

PROG = "drillstring_record"


def build_parser() -> argparse.ArgumentParser:
    ap = tool_parser(
        PROG,
        "Record drillstring topics to a rosbag2 (MCAP) bag directory, or repair one cut short. "
        "ROS arguments after --ros-args. Needs --output DIR (record) or --repair DIR.",
        [
            "drillstring_record --output bags/run1 --ros-args -p use_sim_time:=true",
            "drillstring_record --repair bags/run1",
        ],
    )
    what = ap.add_mutually_exclusive_group(required=True)
    what.add_argument("--output", "-o", help="bag directory to create (record)")
    what.add_argument(
        "--repair",
        metavar="DIR",
        default=None,
        help="turn a cut-short bag directory back into a complete bag "
        "(originals kept as *.mcap.orig); a healthy bag is left as it is",
    )
    ap.add_argument(
        "--topics", nargs="+", default=None, help="topics to record (default: /drillstring/* and /diagnostics)"
    )
    ap.add_argument("--regex", default=None, help="record topics matching this regular expression")
    ap.add_argument("--max-bag-size", type=int, default=0, help="split files at this size in bytes (0: never)")
    ap.add_argument(
        "--max-bag-duration", type=float, default=0.0, help="split files after this many seconds (0: never)"
    )
    ap.add_argument("--force", action="store_true", help="overwrite an existing bag directory")
    return ap


def repair(path: str) -> int:
    from drillstring_observer.io.logs import check_healthy
    from drillstring_observer.io.logs import repair as repair_bag

    t0 = time.perf_counter()
    try:
        healthy = check_healthy(path)
        if healthy is not None:
            print(
                f"{path}: nothing to repair (complete, every chunk intact, metadata.yaml agrees): {healthy.describe()}"
            )
            return 0
        rep = repair_bag(path)
    except OSError as err:
        raise DrillstringError(str(err)) from None
    print(f"{path}: repaired in {time.perf_counter() - t0:.2f} s: {rep.describe()}")
    return 0


def _main(argv: list[str]) -> int:
    own, rclpy_args = split_ros_args(PROG, argv)
    args = build_parser().parse_args(own)
    if args.repair:
        return repair(args.repair)
    if not args.output:
        raise ConfigError("--output DIR is required (or --repair DIR)")

    def make():
        from drillstring_observer.ros.recorder import RecorderNode

        return [
            RecorderNode(args.output, args.topics, args.regex, args.force, args.max_bag_size, args.max_bag_duration)
        ]

    return spin_main(PROG, make, rclpy_args)


def main(argv: list[str] | None = None) -> int:
    return run_cli(PROG, _main, argv, interrupted=0)


if __name__ == "__main__":
    sys.exit(main())
