"""Several nodes in one process: the live part of ``drillstring_monitor``.

``run``: simulator + observer on one executor (live, real time). ``record_demo``:
simulator, observer and recorder on one executor, accelerated with /clock, until the
scenario is simulated and everything published is recorded (the offline analysis of
the bag is the command line's, ``drillstring_observer.cli.monitor``).
"""

from __future__ import annotations

import time
from pathlib import Path

from rclpy.parameter import Parameter

from drillstring_sim.errors import DrillstringError
from drillstring_sim.io import topics as T

SIM_TIME = [Parameter("use_sim_time", value=True)]
DEMO_NOISE = [Parameter("noise_surface_speed", value=0.01), Parameter("noise_motor_current", value=0.1)]


def _spin_until(executor, done, timeout: float) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=0.05)
        if done():
            return True
    return False


STALL_S, CAP_S = 60.0, 900.0  # the demo gives up when no sample is simulated for 60 s, or after 15 min


def record_demo(
    bag_dir: Path, scenario: str, duration: float, real_time_factor: float, rclpy_args: list[str]
) -> tuple[list, dict, dict, float]:
    """Simulate ``duration`` s of ``scenario`` live, observe and record it into ``bag_dir``;
    the stick-slip events the live observer raised, what was published ({topic: messages}: the
    simulator's samples on each of its topics, the observer's estimates), what the recorder
    wrote ({topic: messages}) and the seconds simulated (``duration`` unless the run was cut short:
    on a saturated machine the simulator slows down rather than outrun its subscribers, and the
    demo waits for it as long as it makes progress)."""
    import rclpy

    from drillstring_observer.ros.observer_node import ObserverNode
    from drillstring_observer.ros.recorder import RecorderNode
    from drillstring_sim.ros.process import make_executor
    from drillstring_sim.ros.simulator_node import SimulatorNode

    ctx = rclpy.Context()
    rclpy.init(args=rclpy_args, context=ctx)
    nodes = []
    try:
        sim = SimulatorNode(
            scenario, 100.0, 1e-3, duration, real_time_factor, paused=True, context=ctx, parameter_overrides=DEMO_NOISE
        )
        obs = ObserverNode(context=ctx, parameter_overrides=SIM_TIME)
        rec = RecorderNode(str(bag_dir), force=True, context=ctx, parameter_overrides=SIM_TIME)
        nodes = [sim, obs, rec]
        ex = make_executor(context=ctx)
        for n in nodes:
            ex.add_node(n)
        _wait_for_recorder(ex, rec)
        print(
            f"demo: {sim.scenario.name} scenario, {duration:g} s simulated at {real_time_factor:g}x real time "
            f"(simulator -> observer -> recorder on ROS domain {ctx.get_domain_id()}) ...",
            flush=True,
        )
        finished = _simulate(ex, sim, obs, rec)
        live_events = list(obs.detector.events)
        published = {**{t: sim.k for t in T.SIMULATOR_TOPICS}, T.ESTIMATE_BIT: obs.published}
        simulated = duration if finished else max(sim.k - 1, 0) * sim.period_ns / 1e9
        rec.close()
        ex.shutdown()
        return live_events, published, dict(rec.counts), simulated
    finally:
        for n in nodes:
            if hasattr(n, "close"):
                n.close()
            n.destroy_node()
        rclpy.try_shutdown(context=ctx)


def _wait_for_recorder(ex, rec) -> None:
    """Until the recorder subscribes to every topic of the simulator and the observer."""
    from drillstring_sim.io import topics as T

    wanted = set(T.SIMULATOR_TOPICS) | set(T.OBSERVER_TOPICS)
    if not _spin_until(ex, lambda: (rec.discover() or True) and wanted <= {k for k, v in rec.subs.items() if v}, 20.0):
        missing = wanted - set(rec.subs)
        raise DrillstringError(f"the recorder did not see {', '.join(sorted(missing))} within 20 s (DDS discovery)")


def _simulate(ex, sim, obs, rec) -> bool:
    """Run the simulation to its end (while it makes progress: at most ``STALL_S`` without a new
    sample, ``CAP_S`` in all), then let the observer and the recorder catch up with everything
    published. Whether the simulation reached its end."""
    from drillstring_sim.io import topics as T

    progress = {"k": -1, "at": time.monotonic()}

    def done_or_stalled() -> bool:
        if sim.k != progress["k"]:
            progress.update(k=sim.k, at=time.monotonic())
        return sim.finished or time.monotonic() - progress["at"] > STALL_S

    sim.resume()
    _spin_until(ex, done_or_stalled, CAP_S)
    last = T.TRUTH_BIT
    _spin_until(
        ex,
        lambda: rec.counts.get(last, 0) >= sim.k and rec.counts.get(T.ESTIMATE_BIT, 0) >= obs.published >= sim.k - 5,
        60.0,
    )
    _spin_until(ex, lambda: False, 0.3)
    return bool(sim.finished)


def run(scenario: str, real_time_factor: float, rclpy_args: list[str]) -> int:
    """Simulator and observer live in one process until stopped."""
    from drillstring_observer.ros.observer_node import ObserverNode
    from drillstring_sim.ros.process import spin_main
    from drillstring_sim.ros.simulator_node import SimulatorNode

    return spin_main(
        "drillstring_monitor",
        lambda: [
            SimulatorNode(scenario, 100.0, 1e-3, 0.0, real_time_factor),
            ObserverNode(parameter_overrides=SIM_TIME),
        ],
        rclpy_args,
        multithreaded=True,
    )
