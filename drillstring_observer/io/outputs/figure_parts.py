"""Pieces of report.png that draw what a log measured beside the estimates (issue 24): legends only where
something is labelled, the rig's state as a band, the weight on bit on the inputs panel."""

from __future__ import annotations

import math

import numpy as np

from drillstring_observer.core.analysis import AnalysisResult
from drillstring_observer.core.detection.rig_state import STATES

STATE_COLORS = {
    "not rotating": "0.55",
    "stalled": "tab:purple",
    "rotating": "tab:cyan",
    "off bottom": "tab:olive",
    "on bottom": "tab:blue",
}
BAND = (0.0, 0.05)  # the state band: the bottom 5 % of the overview (axes fraction)


def legend(ax, **kw) -> None:
    """A legend where something is labelled (else matplotlib warns "No artists with labels found")."""
    if ax.get_legend_handles_labels()[0]:
        ax.legend(**kw)


def state_band(ax, tx, changes: list[tuple[float, int]], t_end: float) -> None:
    """The rig's state along the bottom of ``ax``, one colour a state (its name in the legend)."""
    if not changes:
        return
    ends = [t for t, _ in changes[1:]] + [t_end]
    seen = set()
    for (t, code), e in zip(changes, ends):
        if code < 0:  # unknown: no surface speed seen yet
            continue
        name = STATES[code]
        label = None if name in seen else f"rig: {name}"
        seen.add(name)
        ax.axvspan(tx.x(t), tx.x(max(e, t)), ymin=BAND[0], ymax=BAND[1], color=STATE_COLORS[name], lw=0, label=label)


def wob_axis(ax, tx, plot, curve) -> None:
    """The weight on bit (kN, from N) on a third axis of the inputs panel, when the log has it."""
    if "wob" not in plot.series:
        return
    ax3 = ax.twinx()
    ax3.spines["right"].set_position(("axes", 1.06))
    drawn = curve(ax3, tx, plot.series["wob"], 1e-3, color="tab:olive", label="weight on bit [kN]")
    finite = [d[np.isfinite(d)] for d in drawn]
    values = np.concatenate(finite) if finite else np.zeros(0)
    if values.size:
        hi = float(np.percentile(values, 99.5))
        ax3.set_ylim(0.0, 1.1 * hi if math.isfinite(hi) and hi > 0 else 1.0)
    ax3.set_ylabel("weight on bit [kN]", color="tab:olive")


def headline_text(res: AnalysisResult, title: str) -> str:
    obs = res.summary.observer
    share = f", stick/slip-aware on {100 * obs.stick_share:.0f} %" if obs.stick_share is not None else ""
    how = (
        f"estimator: {obs.design} {obs.estimator.value}{share} ({obs.variant.value} variant)"
        if obs.estimated
        else f"no observer estimate: {obs.reason}"
    )
    on = {"estimate": "the estimated bit speed", "measured": "the measured bit speed"}.get(
        res.detector_input.value, "no bit speed"
    )
    return f"{title or 'stick-slip analysis'}    {how}    detector on {on}"
