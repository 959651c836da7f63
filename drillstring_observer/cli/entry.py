"""Console-script entry points of the observer's tools (the names setup.py's console_scripts point at).

Each is ``drillstring_sim.cli.entry.launch`` over the tool's ``module:main``: the interrupt is a quiet
exit until the tool's own ``main`` runs, and BLAS runs on one thread (that module says why). The exit
code of an interrupt is ``NODE`` (0) for the nodes, ``TOOL`` (130) for the offline tools.
"""

from __future__ import annotations

from functools import partial

from drillstring_sim.cli.entry import NODE, TOOL, launch

analyze = partial(launch, "drillstring_observer.cli.analyze:main", TOOL)
observer = partial(launch, "drillstring_observer.cli.observer:main", NODE)
record = partial(launch, "drillstring_observer.cli.record:main", NODE)
replay = partial(launch, "drillstring_observer.cli.replay:main", NODE)
monitor = partial(launch, "drillstring_observer.cli.monitor:main", NODE)
calibrate = partial(launch, "drillstring_observer.cli.calibrate:main", TOOL)
fleet = partial(launch, "drillstring_observer.cli.fleet:main", TOOL)
importer = partial(launch, "drillstring_observer.cli.import:main", TOOL)  # cli/import.py: loaded by name (a keyword)
