"""The package built the way a ROS 2 workspace builds it: ``colcon build`` (colcon-core and colcon-ros from
PyPI, requirements-dev.txt) in a temporary workspace whose src/ holds a copy of the package, then the
install sourced (``install/setup.sh``) and looked at as ``ros2 run`` and ``ros2 launch`` would:

* every console script of setup.py is an executable under ``lib/drillstring_monitor/`` of the prefix that
  ``ament_index_python.get_package_prefix`` finds (where ``ros2 run`` looks);
* ``get_package_share_directory`` finds ``share/drillstring_monitor/`` with every file of config/ (parameter
  files, scenarios, maps, the Foxglove layout), and the installed ``share_file`` finds them there;
* one installed console script runs (``--help``) from the install, not from the source tree.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from test_tool_help import SCRIPTS

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = "drillstring_monitor"
# what the package is built from (setup.py's packages and data_files, colcon's package.xml)
SOURCES = ("setup.py", "setup.cfg", "package.xml", "resource", "config", "drillstring_sim", "drillstring_observer")
CLEARED = ("AMENT_PREFIX_PATH", "COLCON_PREFIX_PATH", "PYTHONPATH", "CMAKE_PREFIX_PATH")


def colcon() -> str:
    """The colcon of this interpreter's environment (the venv's, from requirements-dev.txt)."""
    here = Path(sys.executable).parent / "colcon"
    found = str(here) if here.exists() else shutil.which("colcon")
    assert found, "colcon is not installed: make venv installs it (requirements-dev.txt)"
    return found


def clean_env(tmp: Path) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in CLEARED}
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"
    env["COLCON_HOME"] = str(tmp / "colcon_home")  # no user defaults or mixins
    return env


def sourced(install: Path, env: dict[str, str]) -> dict[str, str]:
    """The environment after ``. install/setup.sh``, as a shell on the rig has it."""
    out = subprocess.run(
        ["sh", "-c", '. "$0/setup.sh" && env -0', str(install)], env=env, capture_output=True, check=True
    ).stdout
    return dict(item.split("=", 1) for item in out.decode().split("\0") if "=" in item)


@pytest.fixture(scope="module")
def workspace(tmp_path_factory):
    """(install dir, sourced environment) of a colcon build of a copy of the package."""
    ws = tmp_path_factory.mktemp("ws")
    src = ws / "src" / PACKAGE
    src.mkdir(parents=True)
    for name in SOURCES:
        path = ROOT / name
        if path.is_dir():
            shutil.copytree(path, src / name, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
        else:
            shutil.copy2(path, src / name)
    env = clean_env(ws)
    build = subprocess.run(
        [colcon(), "build", "--base-paths", "src", "--event-handlers", "console_direct+"],
        cwd=ws,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert build.returncode == 0, build.stdout[-4000:] + build.stderr[-4000:]
    install = ws / "install"
    return install, sourced(install, env)


def test_colcon_sees_an_ament_python_package(workspace):
    install, _ = workspace
    assert (install / PACKAGE / "share" / "ament_index" / "resource_index" / "packages" / PACKAGE).is_file()
    assert (install / PACKAGE / "share" / PACKAGE / "package.xml").is_file()


def test_sourcing_the_install_sets_the_ament_prefix(workspace):
    install, env = workspace
    assert str(install / PACKAGE) in env["AMENT_PREFIX_PATH"].split(os.pathsep)
    assert any(Path(p).is_relative_to(install) for p in env["PYTHONPATH"].split(os.pathsep))


def test_every_console_script_is_where_ros2_run_looks(workspace, monkeypatch):
    packages = pytest.importorskip("ament_index_python.packages")
    install, env = workspace
    monkeypatch.setenv("AMENT_PREFIX_PATH", env["AMENT_PREFIX_PATH"])
    prefix = Path(packages.get_package_prefix(PACKAGE))
    assert prefix == install / PACKAGE
    lib = prefix / "lib" / PACKAGE
    missing = [s for s in SCRIPTS if not (lib / s).is_file() or not os.access(lib / s, os.X_OK)]
    assert missing == [], f"not executable under {lib}"


def test_every_config_file_is_in_the_share_directory(workspace, monkeypatch):
    packages = pytest.importorskip("ament_index_python.packages")
    _, env = workspace
    monkeypatch.setenv("AMENT_PREFIX_PATH", env["AMENT_PREFIX_PATH"])
    share = Path(packages.get_package_share_directory(PACKAGE))
    wanted = sorted(p.name for p in (ROOT / "config").iterdir() if p.is_file())
    assert "foxglove_layout.json" in wanted
    for name in wanted:
        installed = share / "config" / name
        assert installed.is_file(), f"{name} not installed under {share / 'config'}"
        assert installed.read_bytes() == (ROOT / "config" / name).read_bytes()


def run_installed(workspace, args: list[str], tmp_path: Path) -> subprocess.CompletedProcess:
    _, env = workspace
    return subprocess.run(args, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120)


def test_the_installed_code_finds_its_files_through_the_index(workspace, tmp_path):
    install, _ = workspace
    probe = (
        "import drillstring_sim, drillstring_observer; from drillstring_sim.io.share import share_file; "
        "print(drillstring_sim.__file__); print(drillstring_observer.__file__); "
        "print(share_file('config', 'foxglove_layout.json'))"
    )
    out = run_installed(workspace, [sys.executable, "-c", probe], tmp_path)
    assert out.returncode == 0, out.stderr
    sim, observer, layout = map(Path, out.stdout.split())
    assert sim.is_relative_to(install) and observer.is_relative_to(install), "imported from the source tree"
    assert layout == install / PACKAGE / "share" / PACKAGE / "config" / "foxglove_layout.json"


def test_an_installed_console_script_runs(workspace, tmp_path):
    install, _ = workspace
    script = install / PACKAGE / "lib" / PACKAGE / "drillstring_analyze"
    out = run_installed(workspace, [str(script), "--help"], tmp_path)
    assert out.returncode == 0, out.stderr
    assert out.stdout.startswith("usage: drillstring_analyze")
