"""The fast paths give what the plain ones give: the simulator's event search (grid table, scalar
Brent, the no-more-switching bound) and the bag written in blocks (the same messages as mcap's Writer)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from drillstring_sim.core.flow import BLOCK, _scan, block_event, brentq
from drillstring_sim.core.integrator import HybridSimulator, Mode
from drillstring_sim.core.params import DrillStringParams
from drillstring_sim.core.samples import Harmonic
from drillstring_sim.core.scenarios import preset, simulate
from drillstring_sim.errors import BagError
from drillstring_sim.io import topics as T


@pytest.mark.parametrize(
    ("f", "a", "b"),
    [
        (lambda x: x**3 - 2 * x - 5, 2.0, 3.0),
        (lambda x: math.cos(x) - x, 0.0, 1.0),
        (lambda x: math.exp(-3 * x) * math.sin(7 * x) + 0.01, 0.3, 0.6),
        (lambda x: 1e-9 * (x - 1.2345678901234), 0.0, 5.0),
        (lambda x: math.tanh(50 * (x - 0.7)), 0.0, 1.0),
    ],
)
def test_brentq_takes_scipys_steps(f, a, b):
    from scipy.optimize import brentq as scipy_brentq

    for xtol in (1e-13, 1e-6):
        assert brentq(f, a, b, xtol, 4 * np.finfo(float).eps) == scipy_brentq(f, a, b, xtol=xtol)
    with pytest.raises(ValueError, match="different signs"):
        brentq(lambda x: x * x + 1.0, -1.0, 1.0, 1e-13, 1e-15)


def _anchored(sim: HybridSimulator, mode: Mode, armed: bool):
    sim.mode, sim.armed = mode, armed
    flow, act, xeq, geq = sim._equilibrium(mode, armed)
    return flow, xeq, geq, flow.Vinv @ (sim.xi[act] - xeq)


@pytest.mark.parametrize("harmonics", [(), (Harmonic(1500.0, 1.5, 0.0), Harmonic(750.0, 4.1, 1.0))])
@pytest.mark.parametrize(
    ("mode", "armed"), [(Mode.STICK, False), (Mode.SLIP_FORWARD, False), (Mode.SLIP_FORWARD, True)]
)
def test_grid_table_equals_the_exponentials(harmonics, mode, armed):
    sim = HybridSimulator(DrillStringParams(), 125.0, 15000.0, harmonics)
    sim.advance(7.3)  # a state of the stick-slip cycle
    flow, _xeq, geq, c = _anchored(sim, mode, armed)
    h, start = 1e-3, 0.8765
    g, dg = flow.grid_switching(start, h, BLOCK, geq, c)
    g_ref, dg_ref = flow.switching(start + h * np.arange(BLOCK + 1), geq, c)
    assert g.shape == g_ref.shape == (flow.G.shape[0], BLOCK + 1)
    scale = np.abs(flow.GV * c).sum() + np.abs(geq).max()
    assert np.max(np.abs(g - g_ref)) < 1e-13 * scale
    assert np.max(np.abs(dg - dg_ref)) < 1e-13 * scale * np.abs(flow.lam).max()
    gs, dgs = flow.scalar_switching(0, geq, c)
    for tau in (0.0, 0.01, 1.5):
        ref_g, ref_dg = flow.switching(np.array([tau]), geq, c)
        assert gs(tau) == pytest.approx(ref_g[0, 0], rel=1e-13, abs=1e-13 * scale)
        assert dgs(tau) == pytest.approx(ref_dg[0, 0], rel=1e-12, abs=1e-12 * scale)


@pytest.mark.parametrize("harmonics", [(), (Harmonic(1500.0, 1.5, 0.0), Harmonic(750.0, 4.1, 1.0))])
def test_bounded_block_scan_finds_what_the_full_scan_finds(harmonics):
    """``block_event`` (stretches cleared by a bound, the rest scanned point by point) returns the root that
    scanning every grid point of the block returns, from states all over the stick-slip cycle, in every mode."""
    sim = HybridSimulator(DrillStringParams(), 125.0, 15000.0, harmonics)
    h, roots = 1e-3, 0
    modes = ((Mode.STICK, False), (Mode.SLIP_FORWARD, False), (Mode.SLIP_FORWARD, True), (Mode.SLIP_BACKWARD, True))
    for t in np.arange(0.5, 12.0, 0.37):
        sim.advance(t)
        now = sim.mode, sim.armed
        for mode, armed in modes:
            flow, _xeq, geq, c = _anchored(sim, mode, armed)
            for start in (0.0, 0.8765):
                g, dg = flow.grid_switching(start, h, BLOCK, geq, c)
                ref = _scan(flow, geq, c, (start, h), g, dg)
                got = block_event(flow, geq, c, start, h, flow.offsets(geq))
                assert got == ref or (got == -1.0 and start > 0.0 and ref is None)
                roots += ref is not None
        sim.mode, sim.armed = now
    assert roots > 100


def test_no_switching_bound_holds_and_ends_a_steady_scan():
    """In steady rotation the bound proves that the bit never re-enters the stick band; it is never
    claimed where a switching function still reaches 0 later."""
    sim = HybridSimulator(DrillStringParams(), 300.0, 8000.0)
    sim.advance(5.0)
    assert sim.mode is Mode.SLIP_FORWARD and sim.armed
    flow, _xeq, geq, c = _anchored(sim, Mode.SLIP_FORWARD, True)
    taus = np.linspace(0.0, 400.0, 200_001)
    claimed = [t for t in (0.0, 2.0, 10.0, 50.0, 200.0) if flow.never_switches_after(t, geq, c)]
    assert claimed and claimed[-1] == 200.0  # the scan of a steady hour stops early
    g, _ = flow.switching(taus, geq, c)
    for t in claimed:
        assert np.all(g[:, taus >= t] < 0.0)
    # stick-slip: the stuck bit's switching function reaches breakaway again, so no bound is claimed before it
    sim = HybridSimulator(DrillStringParams(), 125.0, 15000.0)
    flow, _xeq, geq, c = _anchored(sim, Mode.STICK, False)
    g, _ = flow.switching(taus, geq, c)
    first = taus[np.argmax(np.any(g >= 0.0, axis=0))]
    assert not any(flow.never_switches_after(t, geq, c) for t in np.arange(0.0, first, 0.25))


def test_steady_hour_equals_its_sampled_solution():
    """An hour of steady rotation (the bound ends the scan) gives the states of the closed form."""
    p = DrillStringParams()
    sim = HybridSimulator(p, 300.0, 8000.0)
    sim.advance(60.0)
    before = sim.events
    out = sim.advance(3600.0, np.array([1800.0, 3600.0]))
    assert sim.events == before
    assert np.all(np.abs(out.bit_speed - out.top_speed) < 1e-9 * out.top_speed)


def _messages(path):
    from mcap.reader import make_reader

    with open(path, "rb") as fh:
        r = make_reader(fh, validate_crcs=True)
        topics = {c.id: c.topic for c in r.get_summary().channels.values()}
        msgs = [
            (topics[m.channel_id], m.log_time, m.publish_time, m.sequence, bytes(m.data))
            for _, _, m in r.iter_messages(log_time_order=False)
        ]
        return msgs, [m.name for m in r.iter_metadata()]


def test_bag_in_blocks_has_the_messages_of_mcaps_writer(tmp_path):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from rosbags.highlevel import AnyReader

    from drillstring_sim.io.sim_bag import write_trajectory

    traj = simulate(preset("perturbed-wob"), rate=100.0, duration=20.0)
    write_trajectory(traj, tmp_path / "fast")
    write_trajectory(traj, tmp_path / "plain", blocks=False)
    fast, fast_meta = _messages(tmp_path / "fast" / "fast_0.mcap")
    plain, plain_meta = _messages(tmp_path / "plain" / "plain_0.mcap")
    assert len(fast) == 4 * 2001 and fast == plain and fast_meta == plain_meta == ["rosbag2"]
    meta = [yaml.safe_load((tmp_path / d / "metadata.yaml").read_text().replace(d, "X")) for d in ("fast", "plain")]
    assert meta[0] == meta[1]
    with AnyReader([tmp_path / "fast"]) as r:
        speeds = [
            r.deserialize(raw, c.msgtype).velocity[0]
            for c, _, raw in r.messages()
            if c.topic == "/drillstring/surface/joint_states"
        ]
    assert np.array_equal(speeds, traj.surface_speed)
    with open(tmp_path / "fast" / "fast_0.mcap", "rb") as fh:
        decoded = {
            ch.topic: msg
            for _, ch, _, msg in make_reader(fh, decoder_factories=[DecoderFactory()]).iter_decoded_messages()
        }
    assert set(decoded) == set(T.SIMULATOR_TOPICS)
    assert decoded[T.WEIGHT_ON_BIT].wrench.force.z == pytest.approx(traj.truth.wob[-1] * traj.scenario.parameters.g)


def test_write_block_splits_files_as_write_does(tmp_path):
    from drillstring_sim.io.bag_writer import BagWriter
    from drillstring_sim.io.sim_bag import trajectory_payloads

    traj = simulate(preset("voltage-step"), rate=100.0, duration=7.0)
    stamps, payloads = trajectory_payloads(traj)
    for name, blocks in (("fast", True), ("plain", False)):
        with BagWriter(
            tmp_path / name, blocks=blocks, max_bag_duration=2.0, flush_period=None, chunk_size=16 * 1024
        ) as w:
            for topic in payloads:
                w.add_topic(topic, T.SIMULATOR_TOPICS[topic])
            if blocks:
                w.write_block(stamps[:300], {t: p[:300] for t, p in payloads.items()})
                w.write_block(stamps[300:], {t: p[300:] for t, p in payloads.items()})
            else:
                for k, ns in enumerate(stamps):
                    for t, p in payloads.items():
                        w.write(t, p[k].tobytes(), int(ns))
    fast = sorted((tmp_path / "fast").glob("*.mcap"))
    plain = sorted((tmp_path / "plain").glob("*.mcap"))
    assert len(fast) == len(plain) == 4
    for a, b in zip(fast, plain):
        assert _messages(a) == _messages(b)
    with pytest.raises(BagError, match="zstd only"):
        BagWriter(tmp_path / "lz4", blocks=True, compression="lz4")
