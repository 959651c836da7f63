"""Console-script entry points of the observer's tools (the names setup.py's console_scripts point at).

Each is ``drillstring_sim.cli.entry.launch`` over the tool's ``module:main``: the interrupt is a quiet
exit until the tool's own ``main`` runs, and BLAS runs on one thread (that module says why). The exit
code of an interrupt is ``NODE`` (0) for the nodes, ``TOOL`` (130) for the offline tools.
"""

from __future__ import annotations

from functools import partial

from drillstring_sim.cli.entry import NODE, TOOL, launch

# nothing preloaded (``launch``'s ``preload``): the tools no longer import scipy.stats, the module it was for
# (``test/test_start_up.py``; ``bench/JOURNAL.md``, 2026-12-24)


def _tool(target: str, interrupted: int):
    return partial(launch, target, interrupted)


analyze = _tool("drillstring_observer.cli.analyze:main", TOOL)
observer = _tool("drillstring_observer.cli.observer:main", NODE)
record = _tool("drillstring_observer.cli.record:main", NODE)
replay = _tool("drillstring_observer.cli.replay:main", NODE)
monitor = _tool("drillstring_observer.cli.monitor:main", NODE)
calibrate = _tool("drillstring_observer.cli.calibrate:main", TOOL)
fleet = _tool("drillstring_observer.cli.fleet:main", TOOL)
importer = _tool("drillstring_observer.cli.import:main", TOOL)  # cli/import.py: loaded by name (a keyword)
