"""The process around the nodes: ROS arguments, executor, spin and clean shutdown.

rclpy is imported inside the functions: a console main can import this module (and
``split_ros_args``) without paying for, or depending on, rclpy until it needs it.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path

from drillstring_sim.errors import ConfigError, DrillstringError


def split_ros_args(prog: str, argv: list[str] | None = None) -> tuple[list[str], list[str]]:
    """(the program's own arguments, the arguments for ``rclpy.init``) of a command line.

    ``argv`` is without the program name (default ``sys.argv[1:]``). ROS arguments are
    found by rcl itself (``rclpy.utilities.remove_ros_args``: every ``--ros-args`` section,
    up to ``--``); ``rclpy.init`` gets the whole line and picks them out again. Without
    ``--ros-args`` rclpy is not imported. Malformed ROS arguments are a ``ConfigError``."""
    argv = list(sys.argv[1:] if argv is None else argv)
    full = [prog, *argv]
    if "--ros-args" not in argv:
        return argv, full
    _check_params_files(argv)
    from rclpy.utilities import remove_ros_args

    try:
        own = remove_ros_args(full)
    except RuntimeError as err:  # rclpy's RCLInvalidROSArgsError, UnknownROSArgsError
        first = str(err).splitlines()[0] if str(err) else type(err).__name__
        raise ConfigError(f"bad ROS arguments: {first.split(', at ')[0]}") from None
    return own[1:], full


def _check_params_files(argv: list[str]) -> None:
    """A ``--params-file`` of a ``--ros-args`` section that is not a readable file is a
    ``ConfigError`` naming it (rcl's own message does not say which one, nor why)."""
    inside = False
    for i, a in enumerate(argv):
        if a == "--ros-args":
            inside = True
        elif a == "--":
            inside = False
        elif inside and a == "--params-file" and i + 1 < len(argv):
            path = Path(argv[i + 1])
            if not path.is_file():
                why = "is a directory" if path.is_dir() else "no such file"
                raise ConfigError(f"--params-file {path}: {why}")


def make_executor(multithreaded: bool = False, context=None):
    """The executor of the entry points. (rclpy's experimental EventsExecutor was tried:
    it lost two thirds of the input and its spin() ignored SIGINT.)"""
    from rclpy.executors import SingleThreadedExecutor

    if multithreaded:
        return _draining_executor(context)
    return SingleThreadedExecutor(context=context)


def _draining_executor(context):
    """A MultiThreadedExecutor whose ``shutdown`` first lets the callbacks already handed to its
    thread pool finish. rclpy's (Jazzy) does not wait for them (its wait is skipped once the flag
    is set) and destroys its guard condition at once; the nodes are destroyed next, so a callback
    still queued in the pool failed with "cannot use Destroyable because destruction was
    requested", and the dropped task printed "The following exception was never retrieved"
    at exit (``drillstring_monitor run`` on SIGINT, 3 of 3 runs)."""
    from rclpy.executors import MultiThreadedExecutor

    class DrainingExecutor(MultiThreadedExecutor):
        def shutdown(self, timeout_sec: float | None = None) -> bool:
            self._executor.shutdown(wait=True)  # rclpy's ThreadPoolExecutor: no new work after the spin loop
            done = super().shutdown(timeout_sec)
            for task in self._futures:  # a callback's own error is raised, not dropped
                if task.done():
                    task.result()
            return done

    return DrainingExecutor(context=context)


def spin_main(prog: str, make_nodes: Callable[[], list], args: list[str] | None, multithreaded: bool = False) -> int:
    """rclpy.init with the process arguments, spin, clean shutdown; startup errors exit 2.

    SIGINT/SIGTERM at any moment (even while the nodes are being made) is a clean exit 0.
    The signals are handled here, in the main thread, not by rclpy's signal thread: a
    signal only sets a flag that the spin loop reads between two waits (≤ 0.2 s), so the
    shutdown (close the nodes' files, destroy them, shut the context down) always runs in
    one order, never concurrently with a callback."""
    import signal

    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.signals import SignalHandlerOptions

    from drillstring_sim.ros.hot_loop import HotLoop

    def interrupt(signum, frame):  # while the nodes are being made: abandon the construction
        raise KeyboardInterrupt

    stop = {"now": False}
    previous = {s: signal.signal(s, interrupt) for s in (signal.SIGINT, signal.SIGTERM)}
    rclpy.init(args=args if args is not None else sys.argv, signal_handler_options=SignalHandlerOptions.NO)
    ctx = rclpy.get_default_context()
    nodes: list = []
    try:
        try:
            nodes = make_nodes()
        except DrillstringError as err:
            print(f"{prog}: error: {err}", file=sys.stderr)
            return 2
        except (KeyboardInterrupt, ExternalShutdownException):
            return 0
        for s in previous:  # from here on a signal asks the loop to stop
            signal.signal(s, lambda signum, frame: stop.__setitem__("now", True))
        executor = make_executor(multithreaded)
        try:
            for n in nodes:
                executor.add_node(n)
            # the lean loop calls the hot callbacks itself, outside the executor's callback groups: only beside a
            # single-threaded executor (a multithreaded one would run a node's timers concurrently with them)
            HotLoop(executor, [] if multithreaded else nodes, ctx).run(lambda: stop["now"])
        except (KeyboardInterrupt, ExternalShutdownException):
            pass
        finally:
            executor.shutdown()
        return 0
    finally:
        _close(nodes)
        rclpy.try_shutdown()
        for s, h in previous.items():
            signal.signal(s, h)


def _close(nodes: list) -> None:
    """Close the nodes' files (those that have ``close``), then destroy the nodes."""
    for n in nodes:
        close = getattr(n, "close", None)
        if close is not None:
            close()
        n.destroy_node()
