"""Writing analysis results: CSV, JSON and the report figure (file adapter)."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np

from drillstring_sim.errors import BagError

from .analysis import AnalysisResult


def _f(x: float) -> str:
    return "" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.6g}"


def write_estimates_csv(res: AnalysisResult, path: Path) -> None:
    sig = res.signals
    cols = {"time_s": sig.t, "surface_speed": sig.surface_speed}
    nan = np.full(sig.t.size, np.nan)
    cols["bit_speed_est"] = res.bit_speed_est if res.z is not None else nan
    cols["torque_on_bit_est"] = res.torque_on_bit_est if res.z is not None else nan
    if sig.bit_speed_true is not None:
        cols["bit_speed_true"] = sig.bit_speed_true
        cols["torque_on_bit_true"] = sig.torque_on_bit_true if sig.torque_on_bit_true is not None else nan
    if sig.bit_speed_measured is not None:
        cols["bit_speed_measured"] = sig.bit_speed_measured
    data = np.column_stack(list(cols.values()))
    with open(path, "w", newline="") as fh:
        fh.write(",".join(cols) + "\n")
        np.savetxt(fh, data, delimiter=",", fmt="%.9g")


def write_events_csv(res: AnalysisResult, path: Path) -> None:
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["time_s", "kind", "severity", "ssi", "period_s", "min_bit_speed", "max_bit_speed"])
        for e in res.detection.events:
            w.writerow([_f(e.time), e.kind, e.severity, _f(e.ssi), _f(e.period), _f(e.min_bit_speed), _f(e.max_bit_speed)])


def write_phases_csv(res: AnalysisResult, path: Path) -> None:
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["start_s", "end_s"])
        for a, b in res.detection.phases:
            w.writerow([_f(a), _f(b)])


def write_summary(res: AnalysisResult, path: Path) -> None:
    path.write_text(json.dumps(res.summary, indent=2, allow_nan=False) + "\n")


def write_report_png(res: AnalysisResult, path: Path, title: str = "") -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sig = res.signals
    t = sig.t
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(12, 7), sharex=True)
    ax1.plot(t, sig.surface_speed, color="0.3", lw=1.0, label="surface speed Ωt")
    if sig.bit_speed_true is not None:
        ax1.plot(t, sig.bit_speed_true, color="tab:green", lw=1.2, label="bit speed (true)")
    if sig.bit_speed_measured is not None:
        ax1.plot(t, sig.bit_speed_measured, color="tab:purple", lw=1.0, label="bit speed (measured)")
    if res.z is not None:
        ax1.plot(t, res.bit_speed_est, color="tab:blue", lw=1.0, ls="--", label=f"bit speed (estimate, {res.summary['observer'].get('design', '')})")
        ax2.plot(t, res.torque_on_bit_est / 1e3, color="tab:blue", lw=1.0, ls="--", label="torque-on-bit (estimate)")
    if sig.torque_on_bit_true is not None:
        ax2.plot(t, sig.torque_on_bit_true / 1e3, color="tab:green", lw=1.2, label="torque-on-bit (true)")
    for ax in (ax1, ax2):
        for a, b in res.detection.phases:
            ax.axvspan(a, b, color="tab:red", alpha=0.12, lw=0)
    colors = {"severe": "tab:red", "mild": "tab:orange", "none": "tab:green"}
    for e in res.detection.events:
        ax1.axvline(e.time, color=colors[e.severity], lw=1.5, ls=":")
        ax1.annotate(f"{e.kind}: {e.severity}\nSSI {e.ssi:.2f}", (e.time, 1.0), xycoords=("data", "axes fraction"),
                     fontsize=8, va="top", ha="left", color=colors[e.severity])
    ax1.set_ylabel("speed [rad/s]")
    ax2.set_ylabel("torque-on-bit [kN·m]")
    ax2.set_xlabel("time [s]  (shaded: stick phases)")
    ax1.legend(loc="upper right", fontsize=8)
    if ax2.lines:
        ax2.legend(loc="upper right", fontsize=8)
    if not res.summary["observer"]["estimated"]:
        ax2.text(0.5, 0.5, "no observer estimate:\n" + res.summary["observer"]["reason"], transform=ax2.transAxes,
                 ha="center", va="center", fontsize=9, wrap=True)
    ax1.set_title(title or "stick-slip analysis")
    ax1.grid(alpha=0.3)
    ax2.grid(alpha=0.3)
    fig.tight_layout()
    try:
        fig.savefig(path, dpi=90)
    except OSError as err:
        raise BagError(f"{path}: cannot write: {err.strerror or err}") from None
    finally:
        plt.close(fig)
