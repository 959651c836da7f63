"""``drillstring_monitor``: several nodes in one process, and the demo (the main job).

``drillstring_monitor run``   simulator + observer on one executor (live, real time)
``drillstring_monitor demo``  simulator, observer and recorder on the voltage-step
scenario, accelerated with /clock; then the recorded bag is analysed offline and the
stick-slip events printed.
``drillstring_monitor status`` the graph's drillstring topics, rates, latest event, health
``drillstring_monitor set NODE PARAM VALUE``  a node's parameter, through its service
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

from drillstring_observer.io.outputs import plural
from drillstring_sim.cli.parser import scenario_help, sub_parser, tool_parser
from drillstring_sim.cli.run import run_cli
from drillstring_sim.errors import ConfigError
from drillstring_sim.ros.process import split_ros_args

PROG = "drillstring_monitor"


def build_parser() -> argparse.ArgumentParser:
    ap = tool_parser(
        PROG,
        "Several nodes in one process, the demo, and a look at (or a change to) the running graph. "
        "ROS arguments after --ros-args.",
        [
            "drillstring_monitor demo --output out",
            "drillstring_monitor status",
            "drillstring_monitor set drillstring_simulator motor_voltage 250",
        ],
    )
    sub = ap.add_subparsers(dest="cmd", required=True, metavar="{demo,run,status,set}", help="what to do")
    d = sub_parser(
        sub,
        "demo",
        "simulate, observe and record a scenario, then analyse the bag",
        "drillstring_monitor demo --output out --duration 30",
    )
    d.add_argument(
        "--output",
        default="out",
        help="output directory, written without asking: its demo_bag/ and analysis/ are overwritten (default out/)",
    )
    d.add_argument("--scenario", default="voltage-step", help=scenario_help())
    d.add_argument("--duration", type=float, default=60.0, help="simulated seconds (default 60)")
    d.add_argument("--real-time-factor", type=float, default=6.0, help="simulated s per wall s (default 6)")
    r = sub_parser(
        sub,
        "run",
        "simulator and observer live in one process, until Ctrl-C",
        "drillstring_monitor run --scenario wob-step --ros-args -p use_sim_time:=true",
    )
    r.add_argument("--scenario", default="voltage-step", help=scenario_help())
    r.add_argument("--real-time-factor", type=float, default=1.0, help="simulated s per wall s (default 1)")
    s = sub_parser(
        sub,
        "status",
        "the graph's drillstring topics and rates, the latest stick-slip event and status, "
        "the nodes' health from /diagnostics",
        "ROS_DOMAIN_ID=7 drillstring_monitor status --window 3",
    )
    s.add_argument("--window", type=float, default=2.0, help="seconds over which the rates are measured (default 2)")
    s.add_argument(
        "--discovery", type=float, default=8.0, help="seconds to wait for the first drillstring topic (default 8)"
    )
    p = sub_parser(
        sub,
        "set",
        "set a node's parameter (rcl_interfaces SetParameters), the value read as YAML",
        [
            "drillstring_monitor set drillstring_simulator motor_voltage 250",
            "drillstring_monitor set drillstring_observer mild_ssi 0.4",
        ],
    )
    p.add_argument("node", help="node name, e.g. drillstring_observer or /ns/drillstring_simulator")
    p.add_argument("param", help="parameter name, e.g. motor_voltage")
    p.add_argument("value", help="new value as YAML: 250 (int), 250.0 (float), true (bool), kalman (string)")
    p.add_argument("--timeout", type=float, default=5.0, help="seconds to wait for the node and its reply (default 5)")
    return ap


def recording_line(published: dict[str, int], recorded: dict[str, int]) -> str:
    """What the recorder kept of what was published, topic by topic: all of it, or exactly what
    was lost (and then what was kept of every topic)."""
    kept = ", ".join(f"{recorded.get(t, 0)} of {n} on {t}" for t, n in published.items())
    lost = {t: n - recorded.get(t, 0) for t, n in published.items() if recorded.get(t, 0) < n}
    if not lost:
        return f"every sample kept: {kept}"
    return (
        "LOST: "
        + ", ".join(f"{k} of {published[t]} on {t}" for t, k in lost.items())
        + f" (the recording is incomplete); kept: {kept}"
    )


def demo(args: argparse.Namespace, rclpy_args: list[str]) -> int:
    from drillstring_observer.io.outputs import prepare_output
    from drillstring_observer.ros.monitor import CAP_S, STALL_S, record_demo

    out = prepare_output(args.output, force=True)
    bag_dir = out / "demo_bag"
    t_start = time.monotonic()
    live_events, published, recorded, simulated = record_demo(
        bag_dir, args.scenario, args.duration, args.real_time_factor, rclpy_args
    )
    t_live = time.monotonic() - t_start
    done, intervals = analyse_bag(bag_dir, out / "analysis", args.scenario)
    print(
        f"live run took {t_live:.1f} s; the live observer raised {plural(len(live_events), 'stick-slip event')}; "
        f"recorded {sum(recorded.values())} messages"
    )
    if simulated < args.duration:
        print(
            f"  CUT SHORT: {simulated:.2f} s of {args.duration:g} s simulated (the simulator made no progress for "
            f"{STALL_S:g} s, or {CAP_S:g} s passed: the machine is too loaded); the bag and the analysis cover only "
            "that"
        )
    print("  " + recording_line(published, recorded))
    print_demo_results(done, intervals, out / "analysis", bag_dir)
    print(advice_line(args.scenario))
    return 0


def advice_line(scenario: str) -> str:
    """The advice for the scenario's stick-slip operating point (its first voltage and WOB)."""
    from drillstring_observer.core.advice import advise
    from drillstring_sim.core.scenarios import value_at
    from drillstring_sim.io.config import load_scenario

    sc = load_scenario(scenario)
    v, w = value_at(sc.voltage, 0.0), value_at(sc.weight_on_bit, 0.0)
    return f"advice at {v:g} V and {w / 1000:g} t (for the rig's parameters): {advise(sc.parameters, v, w).text()}"


class DemoIntervals:
    """The demo's per-interval figures (SSI, stuck share, period between two times), from the
    parts the analysis pipeline hands its writers: the estimated bit speed, the stuck flags
    and the motor voltage of every sample (a 60 s demo: a few thousand samples)."""

    def __init__(self) -> None:
        self.parts: list[tuple] = []

    def __call__(self, part, names: tuple[str, ...]) -> None:
        sig = part.signals
        bit = part.z[:, names.index("bit_speed")] if part.z is not None else None
        self.parts.append((sig.t, bit, part.stuck, sig.motor_voltage))

    def line(self, cycles, a: float, b: float) -> str:
        """SSI, stuck share and period of the estimated bit speed between a and b (s)."""
        import numpy as np

        if not self.parts or any(p[1] is None for p in self.parts):
            return ""
        t, bit, stuck = (np.concatenate([p[k] for p in self.parts]) for k in range(3))
        m = (t >= a) & (t <= b)
        if m.sum() < 10:
            return ""
        wb = bit[m]
        wb = wb[np.isfinite(wb)]
        ssi = (wb.max() - wb.min()) / (2 * max(wb.mean(), 1e-9))
        periods = [c.period for c in cycles if a <= c.start <= b]
        period = f"{np.mean(periods):.2f} s" if periods else "-"
        v = ""
        if all(p[3] is not None for p in self.parts):
            v = f"{np.nanmedian(np.concatenate([p[3] for p in self.parts])[m]):.0f} V, "
        return (
            f"{v}SSI {ssi:.2f}, bit stuck {100 * float(np.mean(stuck[m])):.0f} % of the time, stick-slip period "
            f"{period}"
        )


def analyse_bag(bag_dir: Path, analysis: Path, scenario: str):
    """The offline analysis of the demo's bag through the pipeline every tool takes
    (``io.pipeline.analyze_log``, written to ``analysis``, with estimates.csv and the figure),
    on the scenario's rig: (the ``LogAnalysis``, its interval figures)."""
    from drillstring_observer.core.analysis import AnalysisConfig
    from drillstring_observer.io.logs import load_map
    from drillstring_observer.io.outputs import staged_output
    from drillstring_observer.io.pipeline import analyze_log
    from drillstring_sim.io.config import load_scenario

    params = load_scenario(scenario).parameters
    intervals = DemoIntervals()
    with staged_output(str(analysis), force=True) as tmp:
        done = analyze_log(bag_dir, tmp, params, AnalysisConfig(), load_map(None), True, True, tap=intervals)
    return done, intervals


def print_demo_results(done, intervals: DemoIntervals, analysis: Path, bag_dir: Path) -> None:
    from drillstring_observer.io.outputs import print_events

    res, s = done.result, done.result.summary
    design = s.observer.design if s.observer.estimated else "none"
    print(f"offline analysis of the bag ({s.duration_s:.0f} s at {s.sample_rate_hz:.0f} Hz, observer {design}):")
    print_events(res, t0=done.t_start)
    err = s.estimation_error
    if err and err.bit_speed_rms is not None and err.torque_on_bit_rms is not None:  # None: no estimate after 5 s
        print(
            f"  estimate vs simulator truth after {err.after_s:g} s: bit speed {err.bit_speed_rms:.2f} rad/s RMS, "
            f"torque-on-bit {err.torque_on_bit_rms:.0f} N·m RMS"
        )
    for label, a, b in (("first voltage", 8.0, 20.0), ("second voltage", 40.0, s.duration_s)):
        line = intervals.line(res.detection.cycles, a, b)
        if line:
            print(f"  {label} ({a:g}-{b:g} s): {line}")
    print(
        f"bag: {bag_dir}/   report: {analysis / 'report.png'}   "
        "(summary.json, events.csv, stick_phases.csv, estimates.csv, indicators.csv, results.mcap)"
    )


def inspect(args: argparse.Namespace, rclpy_args: list[str]) -> int:
    """``status`` and ``set``: a short-lived node that looks at (or changes) the running graph."""
    for name in ("window", "discovery", "timeout"):
        v = getattr(args, name, None)
        if v is not None and not (math.isfinite(v) and 0 < v <= 600):
            raise ConfigError(f"--{name} must be in (0, 600] s, got {v!r}")
    if args.cmd == "status":
        from drillstring_observer.ros.graph_status import status

        return status(args.window, args.discovery, rclpy_args)
    from drillstring_observer.ros.param_set import set_parameter

    print(set_parameter(args.node, args.param, args.value, rclpy_args, args.timeout))
    return 0


def _main(argv: list[str]) -> int:
    own, rclpy_args = split_ros_args(PROG, argv)
    args = build_parser().parse_args(own)
    if args.cmd == "demo":
        return demo(args, rclpy_args)
    if args.cmd in ("status", "set"):
        return inspect(args, rclpy_args)
    from drillstring_observer.ros.monitor import run

    return run(args.scenario, args.real_time_factor, rclpy_args)


def main(argv: list[str] | None = None) -> int:
    return run_cli(PROG, _main, argv)


if __name__ == "__main__":
    sys.exit(main())
