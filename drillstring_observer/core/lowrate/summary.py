"""The surface indicators of a whole log in a few figures: the class shares of the time rotating on bottom, the
spreads, the bit's SSI, the string's parameters over depth, episodes, and what could not be computed and why."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from drillstring_observer.core.lowrate.string_depth import StringAt, string_at
from drillstring_observer.core.lowrate.windows import CLASSES, MILD, UNCLASSIFIED, IndicatorRows
from drillstring_sim.core.params import Geometry

RANGE_CHANGE = 0.05  # a new depth range where the string's period has changed by this fraction


@dataclass(frozen=True)
class DepthRange:
    """The string's parameters used over a depth range (the first window's depth's)."""

    from_m: float
    to_m: float
    stiffness: float
    bha_inertia: float
    period_s: float
    travel_time_s: float
    impedance: float
    windows: int
    time_by_class_s: dict[str, float] = field(default_factory=dict)  # the counted windows' time per class


@dataclass(frozen=True)
class Episode:
    """Consecutive counted windows of one class above ``none``."""

    start_ns: int
    end_ns: int
    severity: str
    max_bit_ssi: float
    depth_m: float | None


@dataclass(frozen=True)
class IndicatorSummary:
    window_s: float
    window_why: str
    on_bottom_from: str  # wob | depth | rotating
    windows: int
    counted_windows: int
    counted_time_s: float
    time_by_class_s: dict[str, float]
    share_by_class: dict[str, float | None]
    tsi_median: float | None
    tsi_p90: float | None
    rpm_spread_median: float | None
    bit_ssi_median: float | None
    bit_ssi_p90: float | None
    bit_ssi_max: float | None
    lower_bound_windows: int
    resolved_period_s: float | None  # median of the windows whose samples resolve it
    depth_ranges: list[DepthRange] = field(default_factory=list)
    episodes: list[Episode] = field(default_factory=list)
    measured: dict[str, float | int | None] | None = None  # the downhole tool's SSI beside the estimate
    cannot: list[str] = field(default_factory=list)  # what could not be computed, and why
    tripping_windows: int = 0  # windows the bit rose in (tripping): not counted

    @classmethod
    def nothing(cls, why: str) -> IndicatorSummary:
        """No indicators at all (a log too slow for them), and why."""
        none: dict = dict.fromkeys(("tsi_median", "tsi_p90", "rpm_spread_median", "bit_ssi_median", "bit_ssi_p90"))
        return cls(0.0, "", "", 0, 0, 0.0, {}, {}, **none, bit_ssi_max=None, lower_bound_windows=0,
                   resolved_period_s=None, cannot=[why])  # fmt: skip


def _q(v: np.ndarray, q: float) -> float | None:
    v = v[np.isfinite(v)]
    return round(float(np.percentile(v, q)), 4) if v.size else None


def depth_ranges(rows: IndicatorRows, geometry: Geometry | None) -> list[DepthRange]:
    """The counted windows grouped by depth: a new range where the string's period has changed by RANGE_CHANGE
    from the range's first window's (windows without a depth: one range of the geometry's own string); each with
    the string's parameters used and the time per class."""
    if geometry is None or not len(rows):
        return []
    dur = (rows.end_ns - rows.start_ns) * 1e-9
    known = np.isfinite(rows.depth_m)
    groups: list[tuple[float, float, StringAt, list[int]]] = []
    if (~known).any():
        groups.append((math.nan, math.nan, string_at(geometry), list(np.flatnonzero(~known))))
    start = len(groups)
    for i in np.flatnonzero(known)[np.argsort(rows.depth_m[known], kind="stable")]:
        d = float(rows.depth_m[i])
        s = string_at(geometry, d)
        if len(groups) > start and abs(s.period_s / groups[-1][2].period_s - 1.0) <= RANGE_CHANGE:
            a, _, s0, idx = groups[-1]
            groups[-1] = (a, d, s0, [*idx, int(i)])
        else:
            groups.append((d, d, s, [int(i)]))
    out = []
    for a, b, s, idx in groups:
        ix = np.array(idx)
        by = {c: round(float(dur[ix][rows.cls[ix] == k].sum()), 3) for k, c in enumerate(CLASSES)}
        out.append(DepthRange(a, b, s.stiffness, s.bha_inertia, s.period_s, s.travel_time_s, s.impedance, ix.size, by))
    return out


def episodes(rows: IndicatorRows) -> list[Episode]:
    """Runs of consecutive counted windows (each starting where the last ended) of one class above none."""
    out: list[Episode] = []
    run: list[int] = []

    def close() -> None:
        if run:
            a, b = run[0], run[-1]
            d = rows.depth_m[a : b + 1]
            depth = float(np.nanmedian(d)) if np.isfinite(d).any() else None
            ssi = float(np.nanmax(rows.bit_ssi[a : b + 1]))
            out.append(Episode(int(rows.start_ns[a]), int(rows.end_ns[b]), CLASSES[rows.cls[a]], ssi, depth))
            run.clear()

    for i in range(len(rows)):
        c = int(rows.cls[i])
        joined = run and c == rows.cls[run[-1]] and rows.start_ns[i] == rows.end_ns[run[-1]]
        if not joined:
            close()
        if c >= MILD:
            run.append(i)
    close()
    return out


def _measured(rows: IndicatorRows, mild: float, severe: float) -> dict[str, float | int | None] | None:
    """The downhole tool's SSI beside the estimate, over the counted windows that have both: the class agreement
    and, where the tool's bit does not stop, the median relative error."""
    both = rows.on_bottom & np.isfinite(rows.measured_ssi) & np.isfinite(rows.bit_ssi)
    if not both.any():
        return None
    m, e = rows.measured_ssi[both], rows.bit_ssi[both]
    cls_m = np.where(m >= severe, 2, np.where(m >= mild, 1, 0))
    turning = m < severe
    rel = np.abs(e[turning] - m[turning]) / np.maximum(m[turning], 1e-9)
    return {
        "windows": int(both.sum()),
        "class_agreement": round(float(np.mean(cls_m == rows.cls[both])), 4),
        "median_relative_error_turning": round(float(np.median(rel)), 4) if rel.size else None,
        "measured_ssi_median": _q(m, 50),
    }


def summarize(
    rows: IndicatorRows,
    window: tuple[float, str],
    source: str,
    geometry: Geometry | None,
    cannot: list[str],
    bands: tuple[float, float] = (0.5, 1.0),
) -> IndicatorSummary:
    """The summary of a log's windows (``window``: its length [s] and why; ``bands``: the mild and severe SSI)."""
    counted = rows.on_bottom & (rows.cls != UNCLASSIFIED)
    dur = (rows.end_ns - rows.start_ns) * 1e-9
    t_counted = float(dur[rows.on_bottom].sum())
    by = {c: round(float(dur[counted & (rows.cls == k)].sum()), 3) for k, c in enumerate(CLASSES)}
    total = sum(by.values())
    on = rows.on_bottom
    return IndicatorSummary(
        window_s=round(window[0], 3),
        window_why=window[1],
        on_bottom_from=source,
        windows=len(rows),
        counted_windows=int(on.sum()),
        counted_time_s=round(t_counted, 3),
        time_by_class_s=by,
        share_by_class={c: (round(v / total, 4) if total > 0 else None) for c, v in by.items()},
        tsi_median=_q(rows.tsi[on], 50),
        tsi_p90=_q(rows.tsi[on], 90),
        rpm_spread_median=_q(rows.rpm_spread[on], 50),
        bit_ssi_median=_q(rows.bit_ssi[on], 50),
        bit_ssi_p90=_q(rows.bit_ssi[on], 90),
        bit_ssi_max=_q(rows.bit_ssi[on], 100),
        lower_bound_windows=int((rows.lower_bound & on).sum()),
        resolved_period_s=_q(rows.resolved_period_s[on], 50),
        depth_ranges=depth_ranges(rows.select(counted), geometry),
        episodes=episodes(rows),
        measured=_measured(rows, *bands),
        cannot=list(cannot),
        tripping_windows=int(rows.tripping.sum()),
    )
