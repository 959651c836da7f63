"""The three dependency lists agree with the code: setup.py, requirements*.txt and package.xml.

* every third-party module the installed packages import (``ast``, also imports inside functions) is
  covered by a distribution of setup.py's ``install_requires`` (the ROS ones by its ``ros`` extra), and
  every distribution listed there is imported (no stale entry);
* requirements.txt pins each of them exactly, requirements-dev.txt pins the tools, and neither pins a
  package twice or loosely;
* package.xml has an ``exec_depend`` for each: the ROS package of every ROS module, the rosdep key of
  every distribution that has one, an XML comment "no rosdep key: pip install NAME" for the rest.
"""

from __future__ import annotations

import ast
import re
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("drillstring_sim", "drillstring_observer")

# top-level module -> distribution, where the names differ (otherwise the module's name is the distribution's)
DISTRIBUTION = {"yaml": "PyYAML"}
# ROS modules: from the ROS install on a rig (package.xml names them), from the "ros" extra's wheels elsewhere
ROS_DISTRIBUTION = {
    "rclpy": "ros-jazzy-rclpy",
    "rcl_interfaces": "ros-jazzy-rclpy",
    "builtin_interfaces": "ros-jazzy-rclpy",
    "rosgraph_msgs": "ros-jazzy-rclpy",
    "ament_index_python": "ros-jazzy-rclpy",
    "std_msgs": "ros-jazzy-common-interfaces",
    "sensor_msgs": "ros-jazzy-common-interfaces",
    "geometry_msgs": "ros-jazzy-common-interfaces",
    "diagnostic_msgs": "ros-jazzy-common-interfaces",
}
# distribution -> rosdep key (rosdistro's rosdep/python.yaml); the others need the pip comment in package.xml
ROSDEP_KEY = {
    "numpy": "python3-numpy",
    "scipy": "python3-scipy",
    "pyyaml": "python3-yaml",
    "matplotlib": "python3-matplotlib",
    "lxml": "python3-lxml",
    "tqdm": "python3-tqdm",
}
# imported by the tests, bench and tools only: requirements-dev.txt
TOOLS = ("pytest", "pytest-xdist", "hypothesis", "mcap-ros2-support", "ruff", "mypy", "colcon-core", "colcon-ros")


def norm(name: str) -> str:
    """A distribution name as pip compares them (PEP 503)."""
    return re.sub(r"[-_.]+", "-", name).lower()


def requirement_name(spec: str) -> str:
    return norm(re.split(r"[\[<>=!~;\s]", spec.strip(), maxsplit=1)[0])


def third_party_imports() -> dict[str, set[str]]:
    """{top-level module: the files importing it} of both packages, standard library and own modules left out."""
    out: dict[str, set[str]] = {}
    for pkg in PACKAGES:
        for path in (ROOT / pkg).rglob("*.py"):
            for node in ast.walk(ast.parse(path.read_text())):
                if isinstance(node, ast.Import):
                    names = [a.name for a in node.names]
                elif isinstance(node, ast.ImportFrom) and not node.level and node.module:
                    names = [node.module]
                else:
                    continue
                for name in names:
                    top = name.split(".")[0]
                    if top not in sys.stdlib_module_names and top not in PACKAGES and top != "__future__":
                        out.setdefault(top, set()).add(str(path.relative_to(ROOT)))
    return out


def setup_requirements() -> tuple[list[str], dict[str, list[str]]]:
    """(install_requires, extras_require) of setup.py, read from its source (not run)."""
    tree = ast.parse((ROOT / "setup.py").read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and getattr(node.func, "id", None) == "setup":
            kw = {k.arg: k.value for k in node.keywords}
            return ast.literal_eval(kw["install_requires"]), ast.literal_eval(kw.get("extras_require", ast.Dict()))
    raise AssertionError("no setup() call in setup.py")


def pins(name: str) -> dict[str, str]:
    """{distribution: exact version} of a requirements file; every line must be an exact pin."""
    out = {}
    for line in (ROOT / name).read_text().splitlines():
        line = line.split("#")[0].strip()
        if not line:
            continue
        m = re.fullmatch(r"([A-Za-z0-9][A-Za-z0-9._-]*)(\[[a-z0-9,_-]+\])?==([A-Za-z0-9.+!-]+)", line)
        assert m, f"{name}: {line!r} is not an exact pin"
        assert norm(m[1]) not in out, f"{name}: {m[1]} pinned twice"
        out[norm(m[1])] = m[3]
    return out


IMPORTS = third_party_imports()
INSTALL_REQUIRES, EXTRAS = setup_requirements()


def needed_distribution(module: str) -> str:
    return norm(ROS_DISTRIBUTION.get(module) or DISTRIBUTION.get(module, module))


def test_the_scan_finds_the_known_imports():
    assert {"numpy", "scipy", "yaml", "rclpy", "mcap", "rosbags"} <= set(IMPORTS)


@pytest.mark.parametrize("module", sorted(IMPORTS))
def test_every_imported_module_is_declared(module):
    declared = {requirement_name(r) for r in INSTALL_REQUIRES}
    if module in ROS_DISTRIBUTION:
        declared = {requirement_name(r) for r in EXTRAS.get("ros", [])}
    assert needed_distribution(module) in declared, (
        f"{module} (imported by {', '.join(sorted(IMPORTS[module]))}) is not in setup.py's "
        f"{'ros extra' if module in ROS_DISTRIBUTION else 'install_requires'}: add its distribution, "
        "and to DISTRIBUTION here if the names differ"
    )


def test_every_declared_distribution_is_imported():
    needed = {needed_distribution(m) for m in IMPORTS}
    declared = [requirement_name(r) for r in INSTALL_REQUIRES + [r for rs in EXTRAS.values() for r in rs]]
    assert sorted(set(declared) - needed) == []
    assert len(declared) == len(set(declared)), "a distribution declared twice"


def test_runtime_and_tools_are_pinned_apart():
    runtime, dev = pins("requirements.txt"), pins("requirements-dev.txt")
    assert sorted(set(runtime) & set(dev)) == []
    declared = {requirement_name(r) for r in INSTALL_REQUIRES + [r for rs in EXTRAS.values() for r in rs]}
    assert sorted(declared - set(runtime)) == [], "requirements.txt must pin every declared distribution"
    assert sorted(norm(t) for t in TOOLS if norm(t) not in dev) == [], "requirements-dev.txt must pin the tools"
    assert sorted(norm(t) for t in TOOLS if norm(t) in runtime) == [], "tools belong in requirements-dev.txt"


def package_xml() -> tuple[set[str], set[str]]:
    """(exec_depend keys, pip distributions named by "no rosdep key: pip install NAME" comments) of package.xml."""
    text = (ROOT / "package.xml").read_text()
    keys = {e.text.strip() for e in ET.fromstring(text).iter("exec_depend") if e.text}
    comments = " ".join(re.findall(r"<!--(.*?)-->", text, flags=re.S))
    return keys, {norm(n) for n in re.findall(r"no rosdep key: pip install (\S+)", comments)}


@pytest.mark.parametrize("module", sorted(IMPORTS))
def test_package_xml_covers_every_dependency(module):
    keys, pip_named = package_xml()
    if module in ROS_DISTRIBUTION:
        assert module in keys, f"package.xml: no <exec_depend>{module}</exec_depend>"
        return
    dist = needed_distribution(module)
    if dist in ROSDEP_KEY:
        assert ROSDEP_KEY[dist] in keys, f"package.xml: no <exec_depend>{ROSDEP_KEY[dist]}</exec_depend>"
    else:
        assert dist in pip_named, f"package.xml: {dist} has no rosdep key and no 'no rosdep key: pip install' comment"


def test_package_xml_names_nothing_stale():
    keys, pip_named = package_xml()
    needed = {needed_distribution(m) for m in IMPORTS}
    assert sorted(k for k in keys if k.startswith("python3-") and k not in {ROSDEP_KEY.get(d) for d in needed}) == []
    assert sorted(k for k in keys if not k.startswith("python3-") and k not in ROS_DISTRIBUTION) == []
    assert sorted(pip_named - needed) == []
