"""The numerical core imports numpy/scipy only: never rclpy, rosbags or mcap."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CORE = [
    "drillstring_sim/params.py",
    "drillstring_sim/bit_rock.py",
    "drillstring_sim/model.py",
    "drillstring_sim/integrator.py",
    "drillstring_sim/scenarios.py",
    "drillstring_sim/errors.py",
    "drillstring_observer/design.py",
    "drillstring_observer/observer.py",
    "drillstring_observer/detector.py",
    "drillstring_observer/analysis.py",
]
ALLOWED = {"numpy", "scipy", "math", "dataclasses", "enum", "typing", "collections", "bisect", "warnings", "__future__", "threading", "time", "array"}


@pytest.mark.parametrize("path", CORE)
def test_core_module_imports(path):
    tree = ast.parse((ROOT / path).read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # relative import inside the package: checked by its own entry
                continue
            names = [node.module or ""]
        else:
            continue
        for name in names:
            top = name.split(".")[0]
            assert top in ALLOWED or top == "drillstring_sim", f"{path} imports {name}"
            if top == "drillstring_sim":
                assert f"{name.replace('.', '/')}.py" in CORE, f"{path} imports non-core {name}"
