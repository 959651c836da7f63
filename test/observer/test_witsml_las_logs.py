"""WITSML 1.4.1.1 logs (one file, numbered files, a folder) and LAS 2.0 logs through the
log reader and drillstring_analyze; their bad forms as one line."""

from __future__ import annotations

import subprocess

import numpy as np
import pytest
from helpers import env, tool, trajectory

from bags.rig_exports import LAS_MAP, WITSML_MAP, write_las, write_witsml
from drillstring_observer.io.logs.reader import load_map, read_signals
from drillstring_sim.errors import BagError


@pytest.fixture(scope="module")
def sim():
    return trajectory("voltage-step", rate=100.0, noise=True)


@pytest.fixture
def wmap(tmp_path):
    (tmp_path / "w.yaml").write_text(WITSML_MAP)
    return load_map(tmp_path / "w.yaml")


def test_witsml_numbered_files_are_one_log(tmp_path, sim, wmap):
    files = write_witsml(tmp_path / "w", sim, rows_per_file=700, duration=20.0)
    assert len(files) == 3
    whole, stats = read_signals(tmp_path / "w", wmap)
    first, _ = read_signals(files[0], wmap)  # the first numbered file: it and those after it
    assert stats.reader == "witsml" and whole.t_ns.size == 2001 == first.t_ns.size
    assert np.array_equal(whole.t_ns, first.t_ns)
    assert np.allclose(whole.surface_speed, sim.surface_speed[:2001], atol=1e-5)  # c/s to rad/s
    assert np.allclose(whole.weight_on_bit, sim.truth.wob[:2001], rtol=1e-5)  # kN to N
    assert np.allclose(np.diff(whole.t_ns), 10_000_000)


@pytest.mark.parametrize(
    ("old", "new", "match"),
    [
        (
            'xmlns="http://www.witsml.org/schemas/1series"',
            'xmlns="http://example.com/x"',
            "namespace 'http://example.com/x'",
        ),
        ('version="1.4.1.1"', 'version="2.0"', "WITSML version '2.0' is not read here"),
        ("<data>2026", "<data>garbage", "not an ISO 8601 time"),
        ("</logs>", "", "not well-formed XML"),
    ],
)
def test_bad_witsml_is_one_line(tmp_path, sim, wmap, old, new, match):
    (f,) = write_witsml(tmp_path / "w", sim, rows_per_file=10_000, duration=5.0)
    f.write_text(f.read_text().replace(old, new, 1))
    with pytest.raises(BagError, match=match):
        read_signals(f, wmap)


def test_las_time_index(tmp_path, sim):
    write_las(tmp_path / "log.las", sim, duration=20.0)
    (tmp_path / "l.yaml").write_text(LAS_MAP)
    sig, stats = read_signals(tmp_path / "log.las", load_map(tmp_path / "l.yaml"))
    assert stats.reader == "las" and sig.t_ns.size == 2001
    assert np.allclose(sig.surface_torque, sim.motor_torque[:2001], rtol=1e-5, atol=1e-2)
    assert np.allclose(sig.weight_on_bit, sim.truth.wob[:2001], rtol=1e-5)  # t to N


def test_las_without_time_index_cli(tmp_path):
    (tmp_path / "d.las").write_text(
        "~Version\n VERS. 2.0 :\n WRAP. NO :\n~Well\n NULL. -999.25 :\n~Curve\n DEPT.M : depth\n"
        " RPM.rpm : x\n~A\n100 60\n101 61\n"
    )
    (tmp_path / "l.yaml").write_text(LAS_MAP)
    r = subprocess.run(
        [
            *tool("drillstring_analyze"),
            str(tmp_path / "d.las"),
            "--map",
            str(tmp_path / "l.yaml"),
            "--output",
            str(tmp_path / "out"),
        ],
        env=env(),
        capture_output=True,
        text=True,
    )
    assert r.returncode == 2 and "Traceback" not in r.stderr and "not a time" in r.stderr
