"""Console-script entry points of the simulator's tools, and ``launch``, which every entry point runs.

Importing numpy, scipy and rclpy takes a second or two; a Ctrl-C (or a test harness's
SIGINT) in that time would print a traceback from deep inside an import. Here the
interrupt is a quiet exit until the program's own ``main`` runs, which then handles
signals itself (the nodes through rclpy: exit 0; the offline tools: exit 130).

BLAS runs on one thread unless the environment says otherwise (set before numpy loads
OpenBLAS; child processes and Dask workers inherit it): every matrix here is a few states
wide, and OpenBLAS's threads spinning for work on a busy machine took a 1 h analysis from
6.4 to 14 CPU-seconds (2 cores at load 3; ``bench/RESULTS.md``, "BLAS threads"). One
process per core is how the fleet runs anyway.
"""

from __future__ import annotations

import importlib
import os
import signal
import sys
from functools import partial

NODE, TOOL = 0, 130  # exit code of an interrupt: a node stopping is a normal end
BLAS_THREADS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def launch(target: str, interrupted: int, preload: tuple[str, ...] = ()) -> int:
    """Run ``module:function`` (imported here, after the quiet-interrupt handler is set); its exit code.

    ``preload``: modules imported first, here, at the bottom of the call stack. CPython 3.11 keeps the
    frames' data in 16 KiB chunks and frees a chunk as soon as the frame at its start returns; a module
    whose import runs long loops of calls (scipy.stats builds its ~100 distributions) imported deep in a
    tool's import chain can sit on a chunk's edge and map and unmap a chunk per call: 30 000 mmap/munmap
    pairs, ~0.3 s of system time, before a tool does anything (``bench/RESULTS.md``, "Start-up")."""

    def quiet(signum, frame):
        raise SystemExit(interrupted)

    signal.signal(signal.SIGINT, quiet)
    if interrupted == TOOL:
        route_warnings()
    for var in BLAS_THREADS:
        os.environ.setdefault(var, "1")
    for name in preload:
        importlib.import_module(name)
    module, func = target.split(":")
    main = getattr(importlib.import_module(module), func)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        return main()
    except KeyboardInterrupt:
        print(file=sys.stderr)
        return interrupted


def route_warnings() -> None:
    """A library's warning on an offline tool's console is the tool's own line (``prog: warning: text``),
    not a source path and line number from deep inside matplotlib or numpy (issue 24); a benign one is
    silenced where it arises instead (the report draws no legend without labels)."""
    import warnings

    prog = os.path.basename(sys.argv[0]) or "drillstring"

    def show(message, category, filename, lineno, file=None, line=None):
        print(f"{prog}: warning: {message}", file=sys.stderr if file is None else file)

    warnings.showwarning = show


# the names setup.py's console_scripts point at (a package built on this one keeps its own table)
simulator = partial(launch, "drillstring_sim.cli.sim:main", NODE)
stickslip_map = partial(launch, "drillstring_sim.cli.map:main", TOOL)
