"""Rewrite the README's parameter tables from the nodes' parameter tables (the test checks they agree).

python bench/readme_tables.py
"""

from __future__ import annotations

import re
from pathlib import Path

from drillstring_observer.ros.observer_params import OBSERVER_PARAMS
from drillstring_sim.ros.simulator_params import SIMULATOR_PARAMS

README = Path(__file__).resolve().parents[1] / "README.md"


def main() -> None:
    text = README.read_text()
    for table in (SIMULATOR_PARAMS, OBSERVER_PARAMS):
        pattern = re.compile(rf"<!-- params:{table.node_name} -->.*?<!-- /params -->", re.S)
        text, n = pattern.subn(lambda _m, t=table: t.markdown(), text)
        assert n == 1, table.node_name
    README.write_text(text)


if __name__ == "__main__":
    main()
