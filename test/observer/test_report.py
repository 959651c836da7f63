"""The report figure of a long log: drawn from a min/max envelope, stick phases merged."""

from __future__ import annotations

import numpy as np

from drillstring_observer.report import PLOT_BUCKETS, _spans, envelope


def test_envelope_keeps_every_extreme_and_short_series():
    t = np.arange(1_000_000) * 0.01
    y = np.sin(t) + 0.1 * np.random.default_rng(0).standard_normal(t.size)
    y[123_456] = 9.0  # one spike
    y[500_000:500_050] = np.nan
    te, ye = envelope(t, y)
    assert te.size == ye.size <= 2 * PLOT_BUCKETS
    assert np.nanmax(ye) == 9.0 and np.nanmin(ye) == np.nanmin(y)
    assert np.all(np.diff(te) >= 0)
    short_t, short_y = envelope(t[:6000], y[:6000])
    assert np.array_equal(short_t, t[:6000])
    assert np.array_equal(short_y, y[:6000])


def test_spans_merge_only_below_a_bucket():
    few = [(1.0, 2.0), (3.0, 4.0)]
    assert _spans(few, 100.0) == few
    many = [(k * 4.0, k * 4.0 + 1.5) for k in range(20_000)]  # 22 h of 4 s cycles
    merged = _spans(many, 80_000.0)
    assert len(merged) < len(many) and merged[0][0] == 0.0 and merged[-1][1] == many[-1][1]
    assert all(a < b for a, b in merged)
