from __future__ import annotations

import csv
import json
import subprocess
from pathlib import Path

import pytest
from helpers import env, tool


@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    out = tmp_path_factory.mktemp("an") / "bag"
    subprocess.run(
        [*tool("drillstring_sim"), "--scenario", "voltage-step", "--output", str(out)],
        check=True,
        capture_output=True,
        env=env(),
    )
    return out


def test_outputs_and_columns(bag, tmp_path):
    out = tmp_path / "res"
    r = subprocess.run(
        [*tool("drillstring_analyze"), str(bag), "--output", str(out), "--csv"],
        capture_output=True,
        text=True,
        env=env(),
    )
    assert r.returncode == 0, r.stderr
    with open(out / "estimates.csv") as fh:
        header = next(csv.reader(fh))
    assert header == [
        "time_s",
        "surface_speed_rad_s",
        "bit_speed_est_rad_s",
        "torque_on_bit_est_N_m",
        "bit_speed_true_rad_s",
        "torque_on_bit_true_N_m",
        "flag",
    ]
    with open(out / "events.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0]) == [
        "time_s",
        "kind",
        "severity",
        "ssi",
        "stuck_share",
        "period_s",
        "min_bit_speed_rad_s",
        "max_bit_speed_rad_s",
        "rig_state",  # issue 24: the rig's state at the event
    ]
    assert (
        rows[0]["kind"] == "start"
        and rows[0]["rig_state"] == "on bottom"
        and any(r["severity"] == "severe" for r in rows)
    )
    with open(out / "stick_phases.csv") as fh:
        assert next(csv.reader(fh)) == ["start_s", "end_s", "duration_s"]
    assert "stick phases, detector on the estimated bit speed" in r.stdout and "nan" not in r.stdout
    s = json.loads((out / "summary.json").read_text())
    assert s["observer"]["design"] == "kalman" and s["sample_rate_hz"] == pytest.approx(100.0)
    assert s["estimation_error"]["bit_speed_rms"] < 0.3
    assert s["stick_slip"]["episodes_by_severity"]["severe"] >= 1
    assert (out / "report.png").stat().st_size > 10_000


def test_field_units_on_the_console_csvs_and_figure(tmp_path):
    out = tmp_path / "res"
    r = subprocess.run(
        [
            *tool("drillstring_analyze"),
            str(ROOT / "bags" / "field_hf.bag"),
            "--map",
            str(ROOT / "bags" / "field_map.yaml"),
            "--output",
            str(out),
            "--csv",
            "--units",
            "field",
        ],
        capture_output=True,
        text=True,
        env=env(),
    )
    assert r.returncode == 0, r.stderr
    assert "[rpm]" in r.stdout and "time [UTC]" in r.stdout and "14:40:" in r.stdout and "nan" not in r.stdout
    with open(out / "estimates.csv") as fh:
        header = next(csv.reader(fh))
    assert header[:5] == ["time_utc", "time_s", "surface_speed_rpm", "bit_speed_est_rpm", "torque_on_bit_est_kN_m"]
    with open(out / "events.csv") as fh:
        ev = list(csv.DictReader(fh))
    assert ev and ev[0]["time_utc"].startswith("2026-") and float(ev[0]["max_bit_speed_rpm"]) > 20
    s = json.loads((out / "summary.json").read_text())
    assert s["start_time_utc"].startswith("2026-") and s["timing_s"]["figure"] > 0
    assert (out / "report.png").stat().st_size > 10_000


def test_poles_design_and_params_file(bag, tmp_path):
    params = tmp_path / "rig.yaml"
    params.write_text("Jb: 127.27\n")
    out = tmp_path / "res"
    r = subprocess.run(
        [
            *tool("drillstring_analyze"),
            str(bag),
            "--output",
            str(out),
            "--design",
            "poles",
            "--poles",
            "paper-perturbed",
            "--params",
            str(params),
            "--no-figure",
        ],
        capture_output=True,
        text=True,
        env=env(),
    )
    assert r.returncode == 0, r.stderr
    assert json.loads((out / "summary.json").read_text())["observer"]["design"].startswith("poles(-10,-100")


@pytest.mark.parametrize(
    "args,match",
    [
        (["--poles", "1,2"], "need 5 poles"),
        (["--params", "missing.yaml"], "missing.yaml: no such file"),
    ],
)
def test_errors_are_one_line(bag, tmp_path, args, match):
    r = subprocess.run(
        [*tool("drillstring_analyze"), str(bag), "--output", str(tmp_path / "o"), "--design", "poles", *args],
        capture_output=True,
        text=True,
        env=env(),
    )
    assert r.returncode == 2 and match in r.stderr and r.stderr.count("\n") == 1


def test_not_a_bag(tmp_path):
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"hello world" * 10)
    r = subprocess.run(
        [*tool("drillstring_analyze"), str(junk), "--output", str(tmp_path / "o")],
        capture_output=True,
        text=True,
        env=env(),
    )
    assert r.returncode == 2 and "junk.mcap" in r.stderr and "Traceback" not in r.stderr


ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize(
    "name,expect", [("voltage-step", "severe"), ("wob-step", "clear"), ("perturbed-wob", "severe")]
)
def test_sample_bags(name, expect, tmp_path):
    out = tmp_path / "res"
    r = subprocess.run(
        [*tool("drillstring_analyze"), str(ROOT / "bags" / name), "--output", str(out), "--no-figure"],
        capture_output=True,
        text=True,
        env=env(),
    )
    assert r.returncode == 0, r.stderr
    with open(out / "events.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert any(r["severity"] == expect or r["kind"] == expect for r in rows)
    assert (out / "results.mcap").stat().st_size > 0


def test_sample_field_log_with_its_map(tmp_path):
    out = tmp_path / "res"
    r = subprocess.run(
        [
            *tool("drillstring_analyze"),
            str(ROOT / "bags" / "field_hf.bag"),
            "--map",
            str(ROOT / "bags" / "field_map.yaml"),
            "--output",
            str(out),
        ],
        capture_output=True,
        text=True,
        env=env(),
    )
    assert r.returncode == 0, r.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["observer"]["variant"] == "torque" and s["stick_slip"]["stick_phases"] > 5


def test_chunked_analysis_does_not_depend_on_the_chunk(bag, tmp_path):
    """drillstring_analyze streams the log in chunks (bounded memory on day-long logs): cut
    into 1 000-sample chunks (a cut every 10 s, inside blocks and stick phases) it writes
    what one chunk writes, and what the whole-array analysis of the same signals gives."""
    import numpy as np
    from mcap.reader import make_reader

    from drillstring_observer.core.analysis import AnalysisConfig, analyze
    from drillstring_observer.io.logs.reader import default_map, read_signals
    from drillstring_observer.io.outputs import summary_dict
    from drillstring_observer.io.pipeline import run_analysis
    from drillstring_sim.core.params import DrillStringParams

    P = DrillStringParams()
    outs = {}
    for size in (1000, 1 << 17):
        out = tmp_path / f"c{size}"
        out.mkdir()
        res = run_analysis(bag, out, P, AnalysisConfig(), default_map(), csv=True, figure=False, chunk=size).result
        outs[size] = (out, res)
    (a, ra), (b, rb) = outs[1000], outs[1 << 17]
    for f in ("events.csv", "stick_phases.csv"):
        assert (a / f).read_text() == (b / f).read_text()
    sa, sb = (summary_dict(r.summary) for r in (ra, rb))
    for s in (sa, sb):
        s.pop("timing_s")
    assert sa["stick_slip"] == sb["stick_slip"] and sa["observer"] == sb["observer"] and sa["samples"] == sb["samples"]
    # the default (auto: the stick/slip-aware estimate on this log) chunked equals whole to ~5e-13 of each
    # state's range; the SSI's max (16.7, over windows whose mean bit speed is near 0) amplifies that to ~1e-12
    assert sa["ssi"] == pytest.approx(sb["ssi"], rel=1e-9)
    ea, eb = (np.genfromtxt(d / "estimates.csv", delimiter=",", skip_header=1) for d in (a, b))
    assert ea.shape == eb.shape and np.allclose(ea, eb, rtol=1e-7, atol=1e-7, equal_nan=True)  # 9 digits printed

    def messages(d):
        with open(d / "results.mcap", "rb") as fh:
            return [(c.topic, m.log_time) for _, c, m in make_reader(fh).iter_messages(log_time_order=False)]

    ma, mb = messages(a), messages(b)
    assert ma == mb and sum(t == "/drillstring/stick_slip" for t, _ in ma) == len(ra.detection.events) > 0
    whole = analyze(read_signals(bag)[0], P)
    assert [e.time for e in whole.detection.events] == [e.time for e in rb.detection.events]
    assert whole.detection.phases == rb.detection.phases


@pytest.mark.slow  # a soak of the memory bound (two long runs): make test-slow
def test_memory_does_not_grow_with_the_log(tmp_path, monkeypatch):
    """Bounded memory, the cheap way: with 1 000-sample chunks decoded 3 000 messages at a
    time and 64 kB results.mcap chunks, a 5x longer log (30 chunks instead of 6) peaks at about the same traced
    allocation
    (numpy included); a whole-log analysis would peak 5x higher. With the linear RTS smoother: the default's
    stick/slip-aware pass holds windows of 160 s (its memory is bounded by that, not by the chunk: 30 vs 59 MB
    on these 60 and 300 s logs)."""
    import tracemalloc

    import drillstring_observer.io.logs.sources.base as sources
    import drillstring_observer.io.outputs.results_mcap as report

    monkeypatch.setattr(sources, "BATCH", 3000)
    monkeypatch.setattr(report, "RESULTS_CHUNK", 64 * 1024)

    from drillstring_observer.core.analysis import AnalysisConfig
    from drillstring_observer.io.logs.reader import default_map
    from drillstring_observer.io.pipeline import run_analysis
    from drillstring_sim.core.params import DrillStringParams

    logs = {}
    for dur in (60, 300):
        logs[dur] = tmp_path / f"log{dur}"
        subprocess.run(
            [
                *tool("drillstring_sim"),
                "--scenario",
                "voltage-step",
                "--duration",
                str(dur),
                "--output",
                str(logs[dur]),
            ],
            check=True,
            capture_output=True,
            env=env(),
        )
    peaks = {}
    for dur in (0, 60, 300):  # 0: a warm-up (imports, designs, caches), not traced
        out = tmp_path / f"out{dur}"
        out.mkdir()
        if dur:
            tracemalloc.start()
        res = run_analysis(
            logs[dur or 60],
            out,
            DrillStringParams(),
            AnalysisConfig(estimator="rts"),
            default_map(),
            csv=True,
            figure=True,
            chunk=1000,
        ).result
        if dur:
            peaks[dur] = tracemalloc.get_traced_memory()[1]
            tracemalloc.stop()
        assert res.summary.samples == (dur or 60) * 100 + 1
    assert peaks[300] < 1.4 * peaks[60], peaks  # measured 7.2 vs 8.5 MB; the results (phases, indexes) grow a little


def test_stick_slip_aware_estimator(bag, tmp_path):
    """--estimator smoother: summary.json names it and its estimate is closer to the truth
    than the linear RTS smoother's (the simulator's bag: current variant, 100 Hz); the default
    (auto) keeps it on the whole of this log and says so."""
    err = {}
    for est in ("rts", "smoother", None):
        out = tmp_path / str(est)
        r = subprocess.run(
            [
                *tool("drillstring_analyze"),
                str(bag),
                "--output",
                str(out),
                "--no-figure",
                *(["--estimator", est] if est else []),
            ],
            capture_output=True,
            text=True,
            env=env(),
        )
        assert r.returncode == 0, r.stderr
        s = json.loads((out / "summary.json").read_text())
        assert s["observer"]["estimator"] == (est or "auto")
        assert ("stick_share" in s["observer"]) == (est != "rts")
        err[est] = s["estimation_error"]
    assert err["smoother"]["bit_speed_rms"] < err["rts"]["bit_speed_rms"]
    assert err["smoother"]["torque_on_bit_rms"] < 0.7 * err["rts"]["torque_on_bit_rms"]
    assert s["observer"]["stick_share"] == 1.0 and err[None] == err["smoother"]
