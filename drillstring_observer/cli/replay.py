"""``drillstring_replay LOG``: republish a log onto the ROS graph, like ``ros2 bag play``.

Argument parsing and checks; the replay itself is ``drillstring_observer.ros.replay``.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from drillstring_sim.cli.parser import tool_parser
from drillstring_sim.cli.run import run_cli
from drillstring_sim.errors import BagError, ConfigError
from drillstring_sim.ros.process import split_ros_args

PROG = "drillstring_replay"


def build_parser() -> argparse.ArgumentParser:
    ap = tool_parser(
        PROG,
        __doc__.split("\n\n")[0],
        [
            "drillstring_replay bags/voltage-step --rate 2",
            "drillstring_replay bags/rig_export.csv --map bags/rig_export_csv.yaml --loop",
        ],
    )
    ap.add_argument(
        "log",
        nargs="+",
        help="bag directory, .mcap, .db3, ROS 1 .bag, or with --map a CSV, WITSML or LAS export "
        "(several files of one export, a WITSML log's numbered files say, are one log)",
    )
    ap.add_argument(
        "--rate", type=float, default=1.0, help="log seconds per wall second (default 1; 0 = as fast as possible)"
    )
    ap.add_argument("--loop", action="store_true", help="start over at the end")
    ap.add_argument("--map", default=None, help="field map YAML: publish the mapped signals on the drillstring topics")
    ap.add_argument("--start", type=float, default=0.0, help="skip this many seconds of the log")
    ap.add_argument("--duration", type=float, default=0.0, help="replay this many seconds (0 = to the end)")
    ap.add_argument("--delay", type=float, default=1.0, help="wall seconds to wait for subscribers before starting")
    ap.add_argument(
        "--wait-subscribers",
        type=int,
        default=0,
        metavar="N",
        help="first wait (as long as it takes) until each replayed topic but /clock has N matched subscribers, "
        "then --delay (for them to match the replay in turn; default 0: do not wait)",
    )
    which = ap.add_mutually_exclusive_group()
    which.add_argument("--topics", nargs="+", default=None, help="only these topics (raw mode)")
    which.add_argument(
        "--all-topics",
        action="store_true",
        help="every topic of the log, the recorded estimates and events too (default: only the inputs of an "
        "observer: surface joint states, motor power, weight on bit, with /clock)",
    )
    return ap


def _check(args: argparse.Namespace) -> None:
    for name in ("rate", "start", "duration", "delay"):
        v = getattr(args, name)
        if not (math.isfinite(v) and v >= 0):
            raise ConfigError(f"--{name} must be a finite number >= 0, got {v!r}")


def _topics(args: argparse.Namespace) -> tuple[str, ...] | None:
    """The topics to replay in raw mode (None: every one)."""
    if args.topics is not None:
        return tuple(args.topics)
    if args.all_topics:
        return None
    from drillstring_sim.io.topics import INPUT_TOPICS

    return INPUT_TOPICS


def _main(argv: list[str]) -> int:
    own, rclpy_args = split_ros_args(PROG, argv)
    args = build_parser().parse_args(own)
    _check(args)
    paths = tuple(Path(p) for p in args.log)
    for path in paths:
        if not path.exists():
            raise BagError(f"{path}: no such file or directory")
    if len(paths) > 1 and not args.map:
        raise ConfigError(
            f"{paths[1]}: several files are one log only for a rig export read with --map (CSV, WITSML, LAS)"
        )
    path = paths[0] if len(paths) == 1 else paths
    from drillstring_observer.ros.replay import ReplayOptions, replay

    if args.wait_subscribers < 0:
        raise ConfigError(f"--wait-subscribers must be >= 0, got {args.wait_subscribers}")
    opts = ReplayOptions(
        path,
        args.rate,
        args.loop,
        args.map,
        args.start,
        args.duration,
        args.delay,
        _topics(args),
        args.wait_subscribers,
    )
    return replay(opts, rclpy_args)


def main(argv: list[str] | None = None) -> int:
    return run_cli(PROG, _main, argv, interrupted=0)


if __name__ == "__main__":
    sys.exit(main())
