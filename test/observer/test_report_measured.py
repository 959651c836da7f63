"""The report shows what the log measured (issue 24): a measured torque-on-bit and WOB are drawn, the
rig's state is a band, and no library warning reaches the console."""

from __future__ import annotations

import subprocess
import warnings

import numpy as np
import pytest
from helpers import ROOT, env, tool

from drillstring_observer.core.detection.rig_state import NOT_ROTATING, ON_BOTTOM
from drillstring_sim.core.scenarios import preset, simulate


def lab_csv(path, bit=True):
    """20 s of the varying lab rig at 200 Hz: measured surface and bit speed, torque-on-bit and WOB."""
    tr = simulate(preset("lab-rig-varying"), rate=200.0, duration=20.0)
    rows = np.column_stack([tr.t, tr.surface_speed, tr.truth.bit_speed, tr.truth.tob, tr.truth.wob * 9.81])
    np.savetxt(path, rows, delimiter=",", header="Time,SURF,BIT,TOB,WOB", comments="", fmt="%.6g")
    m = path.with_suffix(".yaml")
    m.write_text(
        "time: {column: Time, unit: s}\nsignals:\n  surface_speed: {column: SURF, unit: rad/s}\n"
        + ("  bit_speed: {column: BIT, unit: rad/s}\n  torque_on_bit: {column: TOB, unit: N.m}\n" if bit else "")
        + "  weight_on_bit: {column: WOB, unit: N}\n"
    )
    return path, m


@pytest.mark.parametrize("bit", [True, False], ids=["measured-bit-and-tob", "surface-only"])
def test_measured_signals_are_drawn_without_warnings(tmp_path, monkeypatch, bit):
    from drillstring_observer.core.analysis import AnalysisConfig
    from drillstring_observer.io import pipeline
    from drillstring_observer.io.logs.field_map import load_map
    from drillstring_sim.io.config import load_params

    log, fmap = lab_csv(tmp_path / "lab.csv", bit)
    plotted, draw = {}, pipeline.draw_report

    def spy(plot, res, path, **kw):
        plotted["series"], plotted["states"] = set(plot.series), [c for _, c in plot.states]
        return draw(plot, res, path, **kw)

    monkeypatch.setattr(pipeline, "draw_report", spy)
    params = load_params(ROOT / "config" / "lab_rig.yaml")
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # "No artists with labels found to put in legend" was one
        (tmp_path / "o").mkdir()
        pipeline.analyze_log(log, tmp_path / "o", params, AnalysisConfig(), load_map(str(fmap)), False, True)
    assert (tmp_path / "o" / "report.png").stat().st_size > 10_000
    assert ({"tob_measured", "bit_measured"} <= plotted["series"]) == bit and "wob" in plotted["series"]
    assert plotted["states"][0] == NOT_ROTATING and ON_BOTTOM in plotted["states"]


def test_the_tool_prints_no_library_warning(tmp_path):
    log, fmap = lab_csv(tmp_path / "lab.csv")
    r = subprocess.run(
        [*tool("drillstring_analyze"), str(log), "--map", str(fmap), "--output", str(tmp_path / "o")],
        capture_output=True,
        text=True,
        env=env(),
        timeout=600,
    )
    assert r.returncode == 0, r.stderr
    assert "Warning" not in r.stderr and "legend" not in r.stderr, r.stderr
