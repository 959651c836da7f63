"""The layers' import rules, checked on every module: core ← io ← ros/cli.

* ``core/`` imports numpy/scipy and the standard library only, and of this project only the
  package's top (``errors``) and core modules (its own package's or the simulator's);
* ``io/`` never imports rclpy or ROS message packages, nor a ``ros``/``cli`` layer;
* ``ros/`` and ``cli/`` may import anything below them.

Relative imports are resolved against the module's own package, so ``from ..io import x``
in a core module is caught like its absolute form.
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("drillstring_sim", "drillstring_observer")
STDLIB = set(sys.stdlib_module_names)
CORE_THIRD_PARTY = {"numpy", "scipy"}
ROS_ONLY = {
    "rclpy",
    "rcl_interfaces",
    "builtin_interfaces",
    "std_msgs",
    "sensor_msgs",
    "geometry_msgs",
    "diagnostic_msgs",
    "rosgraph_msgs",
    "lifecycle_msgs",
}
LAYERS = ("core", "io", "ros", "cli")


def modules(layer: str) -> list[Path]:
    return sorted(p for pkg in PACKAGES for p in (ROOT / pkg / layer).rglob("*.py"))


def imports(path: Path) -> list[str]:
    """Absolute names of every module ``path`` imports (relative imports resolved)."""
    rel = path.relative_to(ROOT).with_suffix("")
    package = list(rel.parts[:-1])
    out = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - (node.level - 1)]
                mod = ".".join(base + ([node.module] if node.module else []))
                out += [mod] if node.module else [f"{mod}.{a.name}" for a in node.names]
            else:
                out.append(node.module or "")
    return out


def layer_of(name: str) -> str | None:
    parts = name.split(".")
    if parts[0] in PACKAGES:
        return parts[1] if len(parts) > 1 and parts[1] in LAYERS else "top"
    return None


def test_every_layer_has_modules():
    for layer in LAYERS:
        assert modules(layer), f"no modules in any {layer}/"


@pytest.mark.parametrize("path", modules("core"), ids=lambda p: str(p.relative_to(ROOT)))
def test_core_imports_numbers_only(path):
    for name in imports(path):
        top = name.split(".")[0]
        if top in PACKAGES:
            assert layer_of(name) in ("core", "top") and name.split(".")[-1] != "__init__", (
                f"{path.name} imports {name}"
            )
            if layer_of(name) == "top":
                assert name in (f"{top}.errors", top), (
                    f"{path.name} imports {name} (only the errors sit at a package's top)"
                )
        else:
            assert top in STDLIB or top in CORE_THIRD_PARTY, f"{path.name} imports {name}"


@pytest.mark.parametrize("path", modules("io"), ids=lambda p: str(p.relative_to(ROOT)))
def test_io_imports_no_ros(path):
    for name in imports(path):
        top = name.split(".")[0]
        assert top not in ROS_ONLY, f"{path.name} imports {name}"
        assert layer_of(name) not in ("ros", "cli"), f"{path.name} imports {name}"


@pytest.mark.parametrize("path", modules("ros"), ids=lambda p: str(p.relative_to(ROOT)))
def test_ros_does_not_import_cli(path):
    for name in imports(path):
        assert layer_of(name) != "cli", f"{path.name} imports {name}"


def test_package_tops_hold_only_errors():
    for pkg in PACKAGES:
        names = sorted(p.name for p in (ROOT / pkg).glob("*.py"))
        assert set(names) <= {"__init__.py", "errors.py"}, f"{pkg}/ holds {names}"


# which concept may import which, inside each layer (a subpackage not listed may import none of its layer)
SUBPACKAGE_DEPS = {
    "drillstring_observer.core": {
        "estimation": set(),
        "smoothing": {"estimation"},
        "detection": set(),
        "rig": set(),
        "advice": set(),
        "analysis": {"estimation", "smoothing", "detection", "wave", "lowrate"},
        "live": {"estimation", "smoothing", "detection", "wave"},
        "wave": {"detection"},
        "lowrate": {"detection"},
    },
    "drillstring_observer.io": {
        "logs": {"units"},
        "outputs": {"units"},
        "fleet": {"logs", "outputs", "pipeline", "units"},
        "pipeline": {"logs", "outputs", "units"},
        "import_bag": {"logs", "units"},
        "units": set(),
    },
}


def _subpackage_cases():
    for layer in SUBPACKAGE_DEPS:
        folder = ROOT / layer.replace(".", "/")
        for path in sorted(folder.rglob("*.py")):
            rel = path.relative_to(folder)
            if rel.parts[0] != "__init__.py":
                yield layer, path


@pytest.mark.parametrize("layer,path", list(_subpackage_cases()), ids=lambda v: getattr(v, "name", v))
def test_subpackages_import_only_the_concepts_below_them(layer, path):
    """A concept's folder imports only the concepts the table puts below it (no loops, a
    direction a reader can follow): e.g. smoothing uses estimation, analysis uses both."""
    folder = ROOT / layer.replace(".", "/")
    own = path.relative_to(folder).parts[0].removesuffix(".py")
    allowed = SUBPACKAGE_DEPS[layer].get(own)
    assert allowed is not None, f"{layer}.{own} is not in SUBPACKAGE_DEPS: say what it may import"
    for name in imports(path):
        if not name.startswith(layer + "."):
            continue
        other = name[len(layer) + 1 :].split(".")[0]
        assert other == own or other in allowed, f"{path.relative_to(ROOT)} imports {name} ({own} -> {other})"
