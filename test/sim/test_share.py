"""drillstring_sim.io.share: the files of share/drillstring_monitor/ found through the ament index when the
package is installed in a sourced workspace, in the source tree otherwise."""

from __future__ import annotations

from pathlib import Path

import pytest

from drillstring_sim.errors import ConfigError
from drillstring_sim.io.share import PACKAGE, ament_share, share_file

ROOT = Path(__file__).resolve().parents[2]


def fake_install(prefix: Path) -> Path:
    """A prefix the ament index knows drillstring_monitor in (as colcon installs it), with one config file."""
    (prefix / "share" / "ament_index" / "resource_index" / "packages").mkdir(parents=True)
    (prefix / "share" / "ament_index" / "resource_index" / "packages" / PACKAGE).write_text("")
    (prefix / "share" / PACKAGE / "config").mkdir(parents=True)
    layout = prefix / "share" / PACKAGE / "config" / "foxglove_layout.json"
    layout.write_text("{}")
    return layout


def test_from_the_source_tree_without_an_index(monkeypatch):
    monkeypatch.delenv("AMENT_PREFIX_PATH", raising=False)
    assert ament_share() is None
    assert share_file("config", "foxglove_layout.json") == ROOT / "config" / "foxglove_layout.json"
    assert share_file("config", "observer.yaml").is_file()


def test_through_the_ament_index_when_installed(monkeypatch, tmp_path):
    pytest.importorskip("ament_index_python")
    layout = fake_install(tmp_path)
    monkeypatch.setenv("AMENT_PREFIX_PATH", str(tmp_path))
    assert ament_share() == tmp_path / "share" / PACKAGE
    assert share_file("config", "foxglove_layout.json") == layout
    # a file the install lacks still comes from the source tree
    assert share_file("config", "observer.yaml") == ROOT / "config" / "observer.yaml"


def test_an_index_without_the_package_falls_back(monkeypatch, tmp_path):
    monkeypatch.setenv("AMENT_PREFIX_PATH", str(tmp_path))
    assert ament_share() is None
    assert share_file("config", "scenario.yaml") == ROOT / "config" / "scenario.yaml"


def test_a_missing_file_names_where_it_looked(monkeypatch):
    monkeypatch.delenv("AMENT_PREFIX_PATH", raising=False)
    with pytest.raises(ConfigError, match=r"config/nothing\.yaml: not found under .*"):
        share_file("config", "nothing.yaml")
