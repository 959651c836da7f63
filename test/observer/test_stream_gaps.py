from __future__ import annotations

from drillstring_sim.core.stream_gaps import StreamGaps


def feed(stamps):
    g = StreamGaps()
    for t in stamps:
        g.add(t)
    return g.lost, g.late


def test_a_regular_stream_with_a_gap_and_a_late_sample():
    ms = 1_000_000
    assert feed([k * 10 * ms for k in range(100)]) == (0, 0)
    assert feed([k * 10 * ms for k in range(100) if k not in (50, 51, 52)]) == (3, 0)
    assert feed([k * 10 * ms for k in range(100)] + [55 * 10 * ms]) == (0, 1)


def test_an_irregular_stream_is_not_judged():
    ms = 1_000_000
    events = [0, 3 * ms, 900 * ms, 950 * ms, 4000 * ms] + [4000 * ms + k * 7 * ms * (k % 5 + 1) for k in range(1, 40)]
    assert feed(events)[0] == 0
