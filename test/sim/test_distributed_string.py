"""The distributed string (drillstring_sim.core.distributed): modes, the two-inertia limit, energy, element count."""

from __future__ import annotations

import time

import numpy as np
import pytest

from drillstring_sim.core.distributed import (
    DcMotor,
    SpeedControl,
    StringScenario,
    analytic_frequencies,
    build_string,
    collar_inertia,
    impedance,
    pipe_inertia,
    rig_geometry,
    simulate_string,
    string_preset,
    travel_time,
)
from drillstring_sim.core.integrator import HybridSimulator
from drillstring_sim.core.params import from_geometry


@pytest.mark.parametrize("length", [1000.0, 3000.0, 5000.0])
def test_natural_frequencies_match_the_pipe_with_an_end_inertia(length):
    g = rig_geometry(length)
    exact = analytic_frequencies(g, 3)
    x = exact * travel_time(g)
    assert np.allclose(x * np.tan(x), pipe_inertia(g) / collar_inertia(g))
    lumped = build_string(g, 40).natural_frequencies(3)
    assert np.allclose(lumped, exact, rtol=2e-3), (lumped, exact)
    # the lumped chain's dispersion error falls as 1/n²
    err10 = abs(build_string(g, 10).natural_frequencies(3)[2] / exact[2] - 1)
    err40 = abs(lumped[2] / exact[2] - 1)
    assert err40 < err10 / 10


def test_impedance_and_travel_time_from_the_geometry():
    g = rig_geometry(3000.0)
    polar = np.pi * (g.Rp**4 - g.rp**4) / 2
    assert impedance(g) == pytest.approx(polar * np.sqrt(g.G * g.rho))
    assert travel_time(g) == pytest.approx(3000.0 / np.sqrt(g.G / g.rho))
    assert 0.9 < travel_time(g) < 1.0  # c ≈ 3.18 km/s


def test_short_stiff_string_recovers_the_two_inertia_model():
    """100 m of pipe (k 9.4 kN·m/rad, τ 31 ms) on the DC motor: the bit speed of the lumped paper model."""
    g = rig_geometry(100.0)
    scn = StringScenario("short", g, DcMotor(((0.0, 125.0),)), weight_on_bit=((0.0, 15000.0),), duration=8.0)
    log = simulate_string(scn, rate=100.0)
    sim = HybridSimulator(from_geometry(g), 125.0, 15000.0, step=1e-3)
    ref = sim.advance(8.0, log.t[1:])
    m = log.t[1:] > 1.0
    err = log.bit_speed[1:][m] - ref.bit_speed[m]
    mean = np.mean(np.abs(ref.top_speed[m]))
    assert np.sqrt(np.mean(err**2)) < 0.03 * mean
    assert abs(np.mean(log.stuck[1:][m]) - np.mean(ref.stuck[m])) < 0.03


@pytest.mark.parametrize("wall, weakening", [(0.0, 0.0), (2.0, 0.0), (2.0, 1.0)])
def test_energy_balance(wall, weakening):
    """Drive work = stored + viscous + friction (bit and wall, Coulomb or velocity-weakening), over stick-slip."""
    scn = string_preset("string-1km").replace(duration=30.0, wall_friction=wall, wall_weakening=(weakening, 1.0))
    e = simulate_string(scn).energy
    assert e["friction"] > 0.5 * e["work_in"]  # mostly the bit's
    assert e["work_in"] == pytest.approx(e["stored"] + e["viscous"] + e["friction"], rel=2e-3)


def test_bit_speed_independent_of_the_element_count_beyond_40():
    """3 km, stick-slip, against 160 elements: from 40 elements on the bit speed is within 5 % of the mean surface
    speed sample by sample (the difference halves with each doubling: the chain smears the wave fronts the stick
    edges send, as 1/n) and the stuck share and peak speed within 1 %. That is for first-mode stick-slip; stops a
    second apart (``string-3km-higher``) need about 160 (the bit speed is 14 % off at 40)."""
    base = string_preset("string-3km").replace(duration=40.0)
    runs = {n: simulate_string(base.replace(elements=n)) for n in (20, 40, 80, 160)}
    ref = runs[160]
    mean = np.mean(ref.top_speed)
    rms = {n: np.sqrt(np.mean((runs[n].bit_speed - ref.bit_speed) ** 2)) / mean for n in (20, 40, 80)}
    assert rms[40] < 0.05 and rms[80] < 0.6 * rms[40] and rms[40] < 0.6 * rms[20], rms
    for n in (40, 80):
        assert abs(runs[n].stuck.mean() - ref.stuck.mean()) < 0.01
        assert runs[n].bit_speed.max() == pytest.approx(ref.bit_speed.max(), rel=0.01)


@pytest.mark.parametrize(
    "name, period",
    [("string-1km", (4.0, 6.5)), ("string-3km", (9.0, 12.5)), ("string-5km", (12.0, 15.5)), ("string-3km-dc", None)],
)
def test_presets_stick_slip(name, period):
    log = simulate_string(string_preset(name).replace(duration=60.0))
    late = log.t > 20.0
    stuck, t = log.stuck[late], log.t[late]
    assert 0.2 < stuck.mean() < 0.8
    starts = t[1:][stuck[1:] & ~stuck[:-1]]
    assert starts.size >= 2
    if period:
        assert period[0] < np.median(np.diff(starts)) < period[1]


def test_soft_drive_cures_the_stick_slip_the_stiff_one_has():
    log = simulate_string(string_preset("string-3km-soft").replace(duration=60.0))
    assert not log.stuck[log.t > 30.0].any()


@pytest.mark.slow
def test_five_km_at_100_hz_for_120_s_is_fast():
    t0 = time.process_time()
    log = simulate_string(string_preset("string-5km"))
    assert log.t.size == 12001
    assert time.process_time() - t0 < 20.0


def test_speed_controller_holds_its_setpoint_in_steady_rotation():
    g = rig_geometry(2000.0)
    z = impedance(g)
    scn = StringScenario("steady", g, SpeedControl(((0.0, 6.0),), 5 * z, z), weight_on_bit=((0.0, 5000.0),))
    log = simulate_string(scn.replace(duration=60.0), rate=20.0)
    late = log.t > 45.0
    assert np.mean(log.top_speed[late]) == pytest.approx(6.0, rel=0.01)
    assert np.mean(log.bit_speed[late]) == pytest.approx(6.0, rel=0.02)
    assert not log.stuck[late].any()


def test_mixed_mode_preset_stops_twice_a_cycle():
    """60 m of collars, thin mud, a Stribeck bit: the stops come 2.6 and 4.2 s apart (the first mode with a held
    top is 5.4 s, the second 1.6 s): the second mode has a share in the stick-slip."""
    scn = string_preset("string-3km-mixed")
    log = simulate_string(scn.replace(duration=70.0))
    late = log.t > 40.0
    stuck, t = log.stuck[late], log.t[late]
    gaps = np.diff(t[1:][stuck[1:] & ~stuck[:-1]])
    first = 2 * np.pi / scn.model().natural_frequencies(1)[0]
    assert gaps.size >= 4
    assert gaps.min() < 0.6 * first < gaps.max()


def test_sections_below_the_pipe():
    """Heavy-weight pipe between the drill pipe and the collars: its inertia is in the string, its stiffness in
    series; none given, the arrays are the uniform string's."""
    import dataclasses

    from drillstring_sim.core.params import Section

    g = rig_geometry(2000.0)
    plain = build_string(g, 40)
    hw = Section(0.0635, 0.0381, 200.0)
    tapered = build_string(dataclasses.replace(g, sections=(hw,)), 40)
    extra = g.rho * np.pi * (hw.R**4 - hw.r**4) / 2 * hw.L
    assert tapered.J.sum() == pytest.approx(plain.J.sum() + extra)
    assert tapered.elements == 44
    # the added inertia lowers the first mode
    assert tapered.natural_frequencies(1)[0] < plain.natural_frequencies(1)[0]
    log = simulate_string(string_preset("string-tapered").replace(duration=30.0))
    assert log.stuck[log.t > 10].any() and log.energy["work_in"] > 0
    # the lumped equivalents: the sections in series with the pipe, their inertia with the pipe's
    lumped = from_geometry(dataclasses.replace(g, sections=(hw,)))
    polar = lambda R, r: np.pi * (R**4 - r**4) / 2
    k = 1 / (g.Lp / (g.G * polar(g.Rp, g.rp)) + hw.L / (g.G * polar(hw.R, hw.r)))
    assert lumped.k == pytest.approx(k) and lumped.Jb == pytest.approx(from_geometry(g).Jb + extra / 3)


def test_load_geometry_from_a_params_file(tmp_path):
    """The analysis needs the geometry itself (not only the lumped fields it gives) to choose the wave relation."""
    from pathlib import Path

    from drillstring_sim.io.config import load_geometry

    root = Path(__file__).resolve().parents[2]
    g = load_geometry(root / "config" / "rig_geometry.yaml")
    assert g.Lp == 1000.0 and g.Jm == 500.0
    assert load_geometry(root / "config" / "deep_well.yaml") is None
    assert load_geometry(None) is None


def test_wall_friction_in_a_params_file_is_read_checked_and_written_back(tmp_path):
    """``geometry: wall_friction`` [N·m/m]: read, refused below 0 with its name, written back by ``geometry_yaml``."""
    from dataclasses import replace

    from drillstring_sim.core.distributed.string import build_string
    from drillstring_sim.errors import ConfigError
    from drillstring_sim.io.config import geometry_yaml, load_geometry

    g = replace(string_preset("string-1km").geometry, wall_friction=2.5)
    path = tmp_path / "walled.yaml"
    path.write_text(geometry_yaml(g))
    assert load_geometry(path) == g
    # the geometry's, unless told otherwise (on the pipe nodes 1..n-1: Lp less one element)
    assert build_string(g, 10).f.sum() == pytest.approx(2.5 * g.Lp * 9 / 10)
    assert build_string(g, 10, 0.0).f.sum() == 0.0
    path.write_text(geometry_yaml(g).replace("wall_friction: 2.5", "wall_friction: -1.0"))
    with pytest.raises(ConfigError, match="wall_friction must be >= 0"):
        load_geometry(path)


def test_tapered_config_is_the_tapered_preset():
    from pathlib import Path

    from drillstring_sim.core.params import from_geometry as lumped
    from drillstring_sim.io.config import load_geometry, load_params

    path = Path(__file__).resolve().parents[2] / "config" / "tapered_string.yaml"
    g = load_geometry(path)
    assert g == string_preset("string-tapered").geometry
    assert load_params(path) == lumped(g)


@pytest.mark.slow
def test_stick_slip_resolved_by_the_step():
    """The Moreau step places stick entries and breakaways to within the step: 1 ms against 0.25 ms, the bit speed
    differs by 0.3 % of the mean surface speed and the stuck share by < 0.1 %."""
    scn = string_preset("string-1km").replace(duration=30.0)
    fine, coarse = simulate_string(scn, step=2.5e-4), simulate_string(scn, step=1e-3)
    assert fine.energy["step"] == 2.5e-4 and coarse.energy["step"] == 1e-3
    rms = np.sqrt(np.mean((coarse.bit_speed - fine.bit_speed) ** 2)) / np.mean(fine.top_speed)
    assert rms < 0.005
    assert abs(coarse.stuck.mean() - fine.stuck.mean()) < 0.002


def test_sections_in_a_params_file_are_checked(tmp_path):
    from drillstring_sim.errors import ConfigError
    from drillstring_sim.io.config import load_params

    head = "geometry: {Rp: 0.0635, rp: 0.0543, Lp: 1000, Rc: 0.1143, rc: 0.0286, Lc: 200, Rh: 0.155, eta: 0.02, "
    for bad, says in (("sections: [{R: 0.07, r: 0.05}]}", "needs L"), ("sections: [{R: 0.2, r: 0.05, L: 9}]}", "Rh")):
        p = tmp_path / "bad.yaml"
        p.write_text(head + bad + "\n")
        with pytest.raises(ConfigError, match=says):
            load_params(p)


def test_higher_mode_preset_stops_about_once_a_second():
    """A light BHA (20 m of collars): the stops come ~1 s apart against a 4.3 s first mode (held top); the second
    and third modes are 1.43 s and 0.84 s."""
    scn = string_preset("string-3km-higher")
    log = simulate_string(scn.replace(duration=60.0))
    late = log.t > 30.0
    stuck, t = log.stuck[late], log.t[late]
    gaps = np.diff(t[1:][stuck[1:] & ~stuck[:-1]])
    first = 2 * np.pi / scn.model().natural_frequencies(1)[0]
    assert gaps.size >= 15 and np.median(gaps) < 0.4 * first
