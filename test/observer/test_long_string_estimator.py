"""The wave-relation estimator (drillstring_observer.core.wave) on logs of the distributed simulator.

Every constant of the estimator comes from the geometry (``WaveString.from_geometry``) and the log's noise; the logs
come from models it does not have (a lumped chain of another element count, wall friction, a velocity-weakening
bit, a soft drive, the DC motor), all with the house's sensor noise (0.01 rad/s, 0.1 A).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from drillstring_observer.core.wave import (
    LUMPED_SHARE,
    LiveWaveEstimator,
    WaveString,
    choose_estimator,
    estimate,
    first_period,
)
from drillstring_observer.core.wave.scores import scores
from drillstring_sim.core.distributed import (
    DcMotor,
    analytic_frequencies,
    impedance,
    rig_geometry,
    simulate_string,
    string_preset,
    travel_time,
)


def run(scn, **kw):
    log = simulate_string(scn.replace(**kw))
    est = estimate(WaveString.from_geometry(scn.geometry), log.t, log.surface_speed_measured, log.drive_torque_measured)
    return log, est, scores(log.t, log.bit_speed, log.stuck, log.surface_speed_measured, est.bit_speed)


def test_constants_come_from_the_geometry():
    g = rig_geometry(3000.0)
    ws = WaveString.from_geometry(g)
    assert ws.impedance == pytest.approx(impedance(g))
    assert ws.travel_time == pytest.approx(travel_time(g))
    assert first_period(g) == pytest.approx(2 * math.pi / analytic_frequencies(g, 1)[0])
    # the mud's loss over one pass down the pipe is a few %: exp(-beta*tau) = exp(-Cp / 2Z)
    assert 0.9 < math.exp(-ws.beta * ws.travel_time) < 0.99


def test_exact_without_noise_on_a_fine_string():
    """Noise-free signals of an 80-element 3 km string: the relation is the pipe's, to 1 % of the mean speed."""
    scn = string_preset("string-3km").replace(duration=50.0, elements=80)
    log = simulate_string(scn)
    est = estimate(WaveString.from_geometry(scn.geometry), log.t, log.top_speed, log.drive_torque, width=1.0)
    m = np.isfinite(est.bit_speed) & (log.t > 5)
    rms = np.sqrt(np.mean((est.bit_speed[m] - log.bit_speed[m]) ** 2))
    assert rms < 0.01 * np.mean(log.top_speed[m])
    assert m.sum() > 0.9 * (log.t > 5).sum()  # NaN only within tau (+ the kernel) of the ends


@pytest.mark.parametrize(
    "name, changes",
    [
        ("string-1km", {"elements": 20, "stribeck": 1.0}),  # coarser chain, velocity-weakening bit
        ("string-3km", {"elements": 80, "wall_friction": 2.0}),  # finer chain, friction along the string
        ("string-3km-dc", {"elements": 60}),  # the paper's DC motor
    ],
)
def test_figures_on_models_the_estimator_does_not_have(name, changes):
    log, est, s = run(string_preset(name), duration=70.0, seed=3, **changes)
    assert s["rms_pct"] <= 5.0, s
    assert s["phases"] >= 3
    assert s["recall"] >= 0.95 and s["false_share"] <= 0.05, s
    assert s["ssi_err_pct"] <= 10.0, s
    assert est.lag >= travel_time(log.scenario.geometry)


def test_five_km_with_the_stiff_drive():
    log, est, s = run(string_preset("string-5km"), seed=4)
    assert s["rms_pct"] <= 5.0 and s["recall"] >= 0.95 and s["false_share"] <= 0.05 and s["ssi_err_pct"] <= 10.0, s
    m = np.isfinite(est.torque_on_bit) & (log.t > 5)
    assert np.sqrt(np.mean((est.torque_on_bit[m] - log.tob[m]) ** 2)) < 0.1 * np.mean(log.tob[m])


def test_soft_drive_no_stops_claimed():
    """The soft drive cures the stick-slip: after the start-up no stop is found on the estimate."""
    scn = string_preset("string-3km-soft").replace(duration=60.0, elements=30)
    log = simulate_string(scn)
    est = estimate(WaveString.from_geometry(scn.geometry), log.t, log.surface_speed_measured, log.drive_torque_measured)
    s = scores(log.t, log.bit_speed, log.stuck, log.surface_speed_measured, est.bit_speed, settle=30.0)
    assert s["phases"] == 0 and s["false_share"] == 0.0 and s["rms_pct"] < 5.0, s


def test_live_is_the_offline_estimate_a_stated_lag_later():
    scn = string_preset("string-3km").replace(duration=40.0, elements=30, drive=DcMotor(((0.0, 60.0),)))
    log = simulate_string(scn)
    ws = WaveString.from_geometry(scn.geometry)
    off = estimate(ws, log.t, log.surface_speed_measured, log.drive_torque_measured)
    live = LiveWaveEstimator(ws, 0.01, width=off.width)
    assert live.lag == pytest.approx(off.lag) and live.lag >= ws.travel_time
    ts, bits = [], []
    for lo in range(0, log.t.size, 137):
        sl = slice(lo, lo + 137)
        t, b, _ = live.feed(log.t[sl], log.surface_speed_measured[sl], log.drive_torque_measured[sl])
        assert t.size == 0 or t[-1] <= log.t[sl][-1] - live.lag
        ts.append(t)
        bits.append(b)
    t, b = np.concatenate(ts), np.concatenate(bits)
    assert np.all(np.diff(t) > 0)
    idx = np.searchsorted(log.t, t)
    ok = np.isfinite(off.bit_speed[idx])
    assert ok.sum() > 0.9 * t.size
    assert np.nanmax(np.abs(b[ok] - off.bit_speed[idx][ok])) < 1e-3 * np.mean(log.top_speed)


def test_choice_from_the_string():
    assert choose_estimator(None).kind == "lumped"
    short = rig_geometry(30.0)
    assert choose_estimator(short).kind == "lumped"
    c = choose_estimator(rig_geometry(1000.0), rate=100.0)
    assert c.kind == "wave" and c.lag == pytest.approx(travel_time(rig_geometry(1000.0)))
    assert c.travel_time / c.period > LUMPED_SHARE
    # against a long stick-slip period a 1 km string is lumped enough
    assert choose_estimator(rig_geometry(1000.0), period=30.0).kind == "lumped"
    assert "samples per travel time" in choose_estimator(rig_geometry(1000.0), rate=5.0).why
    assert "samples per travel time" not in choose_estimator(rig_geometry(1000.0), rate=10.0).why


def test_a_known_wall_friction_comes_off_the_torque_on_bit():
    """The params file's ``geometry: wall_friction`` reaches the simulator and the wave relation (told 0 here
    explicitly: the torque on bit then carries the whole f'·L), and the analysis's choice says it was used."""
    from dataclasses import replace

    from drillstring_observer.core.wave.choice import chosen_string

    base = string_preset("string-3km")
    scn = base.replace(duration=50.0, elements=40, geometry=replace(base.geometry, wall_friction=2.0))
    log = simulate_string(scn)
    errs = {}
    for told in (0.0, None):  # None: the geometry's 2 N·m/m
        ws = WaveString.from_geometry(scn.geometry, wall_friction=told)
        est = estimate(ws, log.t, log.surface_speed_measured, log.drive_torque_measured)
        m = np.isfinite(est.torque_on_bit) & (log.t > 5)
        errs[told] = np.sqrt(np.mean((est.torque_on_bit[m] - log.tob[m]) ** 2)) / np.mean(log.tob[m])
    assert errs[0.0] > 0.5  # f'·L = 6 kN·m against ~6.6 kN·m on the bit
    assert errs[None] < 0.1
    string, choice = chosen_string(scn.geometry, 100.0)
    assert string.wall_torque == pytest.approx(2.0 * scn.geometry.Lp) and "wall friction 2 N·m/m" in choice.why
    assert "wall friction" not in chosen_string(base.geometry, 100.0)[1].why


@pytest.mark.parametrize("variant", ["torque", "current"])
def test_wave_smoother_hook_replaces_the_lumped_bit_columns(variant):
    """``make_wave_smoother`` around the analysis's RTS smoother, fed in chunks as the analyzer feeds it: every row
    comes out once, in order, with the wave relation's bit speed (NaN within τ of the ends, where it cannot be had),
    and the lumped smoother's other columns untouched."""
    from drillstring_observer.core.analysis.analyzer import make_smoother
    from drillstring_observer.core.estimation import ObserverOptions, Variant, design_observer
    from drillstring_observer.core.wave import make_wave_smoother
    from drillstring_sim.core.params import from_geometry

    scn = string_preset("string-3km-dc").replace(duration=40.0, elements=30)
    log = simulate_string(scn)
    params = from_geometry(scn.geometry)
    design = design_observer(params, "kalman", "paper", Variant(variant))
    names = design.system.state_names
    inner = make_smoother("rts", design, params, ObserverOptions(sample_period=0.01))
    sm, choice = make_wave_smoother(inner, scn.geometry, names, variant, params.K, 0.01)
    assert choice.kind == "wave" and "τ" in choice.why
    t_ns = np.round(log.t * 1e9).astype(np.int64)
    if variant == "current":
        u, y = log.command, np.column_stack([log.surface_speed_measured, log.current_measured])
    else:
        u, y = log.drive_torque_measured, log.surface_speed_measured[:, None]
    zs = [sm.feed(t_ns[lo : lo + 1000], u[lo : lo + 1000], y[lo : lo + 1000]) for lo in range(0, t_ns.size, 1000)]
    zs.append(sm.finish())
    z = np.concatenate(zs)
    assert z.shape[0] == t_ns.size
    ws = WaveString.from_geometry(scn.geometry)
    off = estimate(ws, log.t, log.surface_speed_measured, log.drive_torque_measured, width=sm.width)
    ok = np.isfinite(off.bit_speed)
    assert sm.lag >= ws.travel_time
    assert np.allclose(z[ok, names.index("bit_speed")], off.bit_speed[ok], atol=1e-3)
    m = ok & (log.t > 5)
    assert np.sqrt(np.mean((z[m, names.index("bit_speed")] - log.bit_speed[m]) ** 2)) < 0.05 * np.mean(log.top_speed)
    # NaN where the offline estimate is NaN (but a sample at the edge: the fine grid starts where the buffer does)
    assert np.count_nonzero(np.isfinite(z[:, names.index("bit_speed")]) != ok) <= 2
    assert np.isfinite(z[:, names.index("twist")]).all()
    assert 0.0 <= sm.credibility().backward_share < 0.05  # counted as rows go out (the verdict: its own tests)


def test_tapered_string_marched_section_by_section():
    """The heavy-weight pipe told: within target; not told (the drill pipe taken to the collars): worse."""
    scn = string_preset("string-tapered").replace(duration=60.0)
    log = simulate_string(scn)
    out = {}
    import dataclasses

    for told in ((), scn.geometry.sections):
        ws = WaveString.from_geometry(dataclasses.replace(scn.geometry, sections=told))
        est = estimate(ws, log.t, log.surface_speed_measured, log.drive_torque_measured)
        out[len(told)] = scores(log.t, log.bit_speed, log.stuck, log.surface_speed_measured, est.bit_speed)
        assert est.lag >= ws.total_travel_time
    s = out[1]
    assert s["rms_pct"] <= 5.0 and s["recall"] >= 0.95 and s["false_share"] <= 0.05 and s["ssi_err_pct"] <= 10.0, s
    assert out[0]["rms_pct"] > 2 * s["rms_pct"]


@pytest.mark.parametrize("name", ["string-3km", "string-tapered"])
def test_credibility_catches_a_pipe_told_off(name):
    """Right: credible. Told 10 % too long (always caught) or too short (caught on these two strings; not on
    1 and 5 km, ``check``'s docstring): the estimate turns backwards around the stops."""
    import dataclasses

    from drillstring_observer.core.wave import credibility

    scn = string_preset(name).replace(duration=50.0)
    log = simulate_string(scn)
    mean = float(np.mean(log.surface_speed_measured))
    verdict = {}
    for f in (0.9, 1.0, 1.1):
        ws = WaveString.from_geometry(dataclasses.replace(scn.geometry, Lp=f * scn.geometry.Lp))
        est = estimate(ws, log.t, log.surface_speed_measured, log.drive_torque_measured)
        verdict[f] = credibility(ws, est, 0.01, mean)
    assert verdict[1.0].credible, verdict[1.0]
    assert not verdict[1.1].credible and "length" in verdict[1.1].why
    assert not verdict[0.9].credible


def test_velocity_weakening_wall_friction_is_beyond_the_relation_and_flagged():
    """Friction along the pipe whose static value exceeds the sliding one (a deviated well): sections of the pipe
    stop on the wall, which the wave relation has no term for. The estimate is then far off (20-60 %), and the
    credibility check says so: the tool does not hand it out as good."""
    from drillstring_observer.core.wave import credibility

    scn = string_preset("string-3km").replace(duration=50.0, wall_friction=2.0, wall_weakening=(0.5, 1.0))
    log = simulate_string(scn)
    ws = WaveString.from_geometry(scn.geometry, wall_friction=2.0)
    est = estimate(ws, log.t, log.surface_speed_measured, log.drive_torque_measured)
    s = scores(log.t, log.bit_speed, log.stuck, log.surface_speed_measured, est.bit_speed)
    assert s["rms_pct"] > 10.0
    verdict = credibility(ws, est, 0.01, float(np.mean(log.surface_speed_measured)))
    assert not verdict.credible and "backwards" in verdict.why


def test_the_analysis_takes_the_wave_relation_when_told_the_string():
    """``AnalysisConfig(geometry=...)`` (``drillstring_analyze --params`` with a ``geometry:`` block): the analysis's
    bit speed is the wave relation's, and the summary says which model and why; without it, the lumped one."""
    from drillstring_observer.core.analysis import AnalysisConfig, Signals, analyze
    from drillstring_sim.core.params import from_geometry

    scn = string_preset("string-3km").replace(duration=40.0, elements=30)
    log = simulate_string(scn)
    sig = Signals(
        t_ns=np.round(log.t * 1e9).astype(np.int64),
        surface_speed=log.surface_speed_measured,
        surface_torque=log.drive_torque_measured,
        bit_speed_true=log.bit_speed,
        torque_on_bit_true=log.tob,
    )
    errs = {}
    for geo in (None, scn.geometry):
        res = analyze(sig, from_geometry(scn.geometry), AnalysisConfig(geometry=geo))
        errs[geo is None] = res.summary.estimation_error.bit_speed_rms / np.mean(log.top_speed)
        model = res.summary.observer.string_model
        assert (model is not None and model.kind == "wave" and "τ" in model.why) == (geo is not None)
        if geo is None:  # the summary says what the two-inertia model assumes, and what to give
            assert model.kind == "lumped" and model.travel_time_s is None and "geometry: in --params" in model.why
    assert errs[False] < 0.05 < 0.5 < errs[True]


def test_higher_mode_stick_slip():
    """Stops about once a second, the higher modes dominating (a light BHA): the relation does not care which
    mode moves the bit."""
    log, est, s = run(string_preset("string-3km-higher"), duration=60.0, seed=5)
    assert s["phases"] >= 10
    assert s["rms_pct"] <= 10.0 and s["recall"] >= 0.95 and s["false_share"] <= 0.05 and s["ssi_err_pct"] <= 10.0, s
