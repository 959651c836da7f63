"""report.png's panels for a log with surface indicators and no observer estimate (a rig's 1 Hz log, issue 25):
the overview draws the bit's SSI estimated from the surface torque per window (coloured by class) with the torque
spread index and the bit's depth, counted (on-bottom) windows shaded; the zoom panel shows the worst hour."""

from __future__ import annotations

import numpy as np

from drillstring_observer.core.analysis import AnalysisResult
from drillstring_observer.core.lowrate import CLASSES, UNCLASSIFIED
from drillstring_observer.io.outputs.figure_parts import legend

CLASS_COLORS = {"none": "tab:green", "mild": "tab:orange", "severe": "tab:red"}
HOUR = 3600.0


def _steps(ax, tx, rows, sel, y, top: float, **style) -> None:
    """``y`` per window as horizontal steps over the windows ``sel``, at most ``top`` (the axis' scale)."""
    x0, x1 = tx.x(rows.start_ns[sel] * 1e-9), tx.x(rows.end_ns[sel] * 1e-9)
    ax.hlines(np.minimum(y, top)[sel], x0, x1, **style)


def indicator_top(res: AnalysisResult, least: float = 1.4) -> float:
    """The overview's SSI scale for the indicators: 1.2 × the 95th percentile of their counted windows' bit SSI and
    torque spread, at least ``least``."""
    rows = res.indicators
    if rows is None or not len(rows):
        return least
    v = np.concatenate([rows.bit_ssi[rows.on_bottom], rows.tsi[rows.on_bottom]])
    v = v[np.isfinite(v)]
    return max(least, 1.2 * float(np.percentile(v, 95))) if v.size else least


def draw_indicator_overview(ax, tx, res: AnalysisResult, top: float) -> bool:
    """The indicators over the whole log on the overview axis; False when there are none to draw."""
    rows = res.indicators
    if rows is None or not len(rows) or not np.isfinite(rows.tsi).any():
        return False
    _draw(ax, tx, res, np.ones(len(rows), bool), top)
    ax.set_title("")
    return True


def _draw(ax, tx, res: AnalysisResult, sel: np.ndarray, top: float) -> None:
    rows = res.indicators
    assert rows is not None
    on = sel & rows.on_bottom
    # consecutive counted windows as one stretch (a day of 1 Hz log has 10 000 windows: one patch a stretch)
    edge = np.diff(np.r_[0, on.astype(np.int8), 0])
    first, last = np.flatnonzero(edge == 1), np.flatnonzero(edge == -1) - 1
    for a, b in zip(tx.x(rows.start_ns[first] * 1e-9), tx.x(rows.end_ns[last] * 1e-9), strict=True):
        ax.axvspan(a, b, ymin=0.05, ymax=1.0, color="tab:blue", alpha=0.05, lw=0)

    def steps(which, y, **style) -> None:
        _steps(ax, tx, rows, which, y, top, **style)

    for k, name in enumerate(CLASSES):
        m = sel & (rows.cls == k)
        if m.any():
            steps(m, rows.bit_ssi, colors=CLASS_COLORS[name], lw=2.0, label=f"bit SSI from the surface torque: {name}")
    rest = sel & (rows.cls == UNCLASSIFIED) & np.isfinite(rows.bit_ssi)
    if rest.any():
        steps(rest, rows.bit_ssi, colors="0.6", lw=1.0, label="bit SSI (not counted)")
    steps(sel, rows.tsi, colors="k", lw=0.8, linestyles="dotted", label="torque spread (Tmax − Tmin)/Tavg")
    if np.isfinite(rows.measured_ssi[sel]).any():
        steps(sel, rows.measured_ssi, colors="tab:purple", lw=1.0, label="SSI measured downhole")
    if np.isfinite(rows.depth_m[sel]).any():
        ax2 = ax.twinx()
        mid = 0.5 * (rows.start_ns[sel] + rows.end_ns[sel]) * 1e-9
        ax2.plot(tx.x(mid), rows.depth_m[sel], color="tab:brown", lw=1.0)
        ax2.invert_yaxis()
        ax2.set_ylabel("bit depth [m]", color="tab:brown")
        ax.plot([], [], color="tab:brown", lw=1.0, label="bit depth [m] (right)")
    legend(ax, loc="upper left", fontsize=7, ncol=3)


def worst_hour(rows) -> tuple[float, float] | None:
    """The hour (or the whole log, if shorter) of the highest mean bit SSI over its counted windows [s]."""
    if rows is None or not len(rows):
        return None
    t0, t1 = rows.start_ns * 1e-9, rows.end_ns * 1e-9
    if t1[-1] - t0[0] <= HOUR:
        return float(t0[0]), float(t1[-1])
    score = np.where(rows.on_bottom & np.isfinite(rows.bit_ssi), rows.bit_ssi, 0.0)
    if not score.any():
        score = np.where(rows.on_bottom & np.isfinite(rows.tsi), rows.tsi, 0.0)
    c = np.concatenate(([0.0], np.cumsum(score)))
    ends = np.searchsorted(t0, t0 + HOUR)
    best = int(np.argmax(c[ends] - c[np.arange(t0.size)]))
    return float(t0[best]), float(t0[best] + HOUR)


def draw_worst_hour(ax, tx, res: AnalysisResult) -> bool:
    """The worst hour's indicators on the zoom axis (cleared first); False when there are none."""
    rows = res.indicators
    span = worst_hour(rows)
    if rows is None or span is None or not np.isfinite(rows.tsi).any():
        return False
    ax.clear()
    a, b = span
    sel = (rows.end_ns * 1e-9 > a) & (rows.start_ns * 1e-9 < b)
    finite = np.concatenate([v[sel][np.isfinite(v[sel])] for v in (rows.bit_ssi, rows.tsi)])
    top = max(1.4, 1.1 * float(finite.max())) if finite.size else 1.4
    _draw(ax, tx, res, sel, top)
    ax.set_ylim(0, top)
    ax.set_xlim(tx.x(a), tx.x(b))
    ind = res.summary.indicators
    why = f", window {ind.window_s:.3g} s" if ind is not None else ""
    ax.set_title(f"zoom on the worst hour of the surface indicators{why}; shaded: on bottom", fontsize=9, loc="left")
    ax.set_ylabel("SSI, spread")
    return True
