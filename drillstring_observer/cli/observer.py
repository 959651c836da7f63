"""``drillstring_observer``: the live PI observer and stick-slip detector node."""

from __future__ import annotations

import argparse
import sys

from drillstring_observer.core.estimation import POLE_PRESETS, Variant, design_names
from drillstring_sim.cli.parser import tool_parser
from drillstring_sim.cli.run import run_cli
from drillstring_sim.ros.process import spin_main, split_ros_args

PROG = "drillstring_observer"


def build_parser() -> argparse.ArgumentParser:
    ap = tool_parser(
        PROG,
        "Live PI observer and stick-slip detector node. "
        "ROS parameters after --ros-args (e.g. -p use_sim_time:=true --params-file config/observer.yaml).",
        [
            "drillstring_observer --variant torque --ros-args -p use_sim_time:=true",
            "drillstring_observer --ros-args --params-file config/observer.yaml",
        ],
    )
    ap.add_argument("--design", choices=design_names(), default="kalman", help="gain design (default kalman)")
    ap.add_argument(
        "--poles",
        default="paper",
        help=f"pole set for --design poles: {' | '.join(POLE_PRESETS)} | p1,p2,... (rad/s, negative) (default paper)",
    )
    ap.add_argument(
        "--variant",
        choices=tuple(v.value for v in Variant),
        default="current",
        help="current: voltage in, speed+current out; torque: surface torque in, speed out (default current)",
    )
    ap.add_argument(
        "--params", default="", help="rig parameters YAML, e.g. config/rig_parameters.yaml (default Table 1-2)"
    )
    return ap


def _main(argv: list[str]) -> int:
    own, rclpy_args = split_ros_args(PROG, argv)
    args = build_parser().parse_args(own)

    def make():
        from drillstring_observer.ros.observer_node import ObserverNode

        return [ObserverNode(args.design, args.poles, args.variant, args.params)]

    return spin_main(PROG, make, rclpy_args)


def main(argv: list[str] | None = None) -> int:
    return run_cli(PROG, _main, argv, interrupted=0)


if __name__ == "__main__":
    sys.exit(main())
