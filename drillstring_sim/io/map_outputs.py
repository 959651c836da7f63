"""The stick-slip map's files: map.csv and map.png (file adapter)."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from drillstring_sim.core.stickslip_map import MapPoint
from drillstring_sim.errors import BagError

RPM = 60.0 / (2.0 * math.pi)  # rpm per rad/s
COLUMNS = (
    "voltage_V",
    "surface_speed_rad_s",
    "wob_kg",
    "start",
    "ssi",
    "stick_fraction",
    "period_s",
    "severity",
    "set_speed_rad_s",
)


def write_map_csv(points: list[MapPoint], path: Path) -> None:
    def f(x: float) -> str:
        return "" if isinstance(x, float) and math.isnan(x) else f"{x:.6g}"

    try:
        with open(path, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(COLUMNS)
            for p in points:
                w.writerow(
                    [
                        f(p.voltage),
                        f(p.surface_speed),
                        f(p.wob),
                        p.start,
                        f(p.ssi),
                        f(p.stick_fraction),
                        f(p.period),
                        p.severity,
                        f(p.set_speed),
                    ]
                )
    except OSError as err:
        raise BagError(f"{path}: cannot write: {err.strerror or err}") from None


def draw_map(points: list[MapPoint], path: Path, at: tuple[float, float] | None = None, title: str = "") -> None:
    """map.png: SSI over surface speed (rpm) × WOB (t), the stick-slip boundary, the operating point."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    starts = list(dict.fromkeys(p.start for p in points))  # rest first when both were run
    both = points
    points = [p for p in both if p.start == starts[0]]  # the heat map: the first start's runs
    wobs = sorted({p.wob for p in points})
    rows = [sorted((p for p in points if p.wob == w), key=lambda p: p.setting) for w in wobs]  # one row per WOB
    n = min(len(r) for r in rows)
    ssi = np.array([[p.ssi for p in r[:n]] for r in rows])
    stuck = np.array([[p.stick_fraction for p in r[:n]] for r in rows])
    speed = np.array([[p.surface_speed * RPM for p in r[:n]] for r in rows])
    wob_t = np.array(wobs) / 1000.0
    fig, ax = plt.subplots(figsize=(9, 6))
    x = np.nanmean(speed, axis=0) if len(wobs) > 1 else speed[0]
    mesh = ax.pcolormesh(x, wob_t, np.clip(ssi, 0, 2.0), shading="nearest", cmap="magma_r", vmin=0, vmax=2.0)
    fig.colorbar(mesh, ax=ax, label="SSI (second half of each run)")
    if len(wobs) > 1 and n > 1:
        ax.contour(x, wob_t, (stuck > 0).astype(float), levels=[0.5], colors="tab:cyan", linewidths=2)
        for other in starts[1:]:  # the other start's boundary, dashed (bistable: it can lie higher)
            rows2 = [
                sorted((p for p in both if p.wob == w and p.start == other), key=lambda p: p.setting)[:n] for w in wobs
            ]
            stuck2 = np.array([[p.stick_fraction for p in r] for r in rows2])
            if stuck2.shape == stuck.shape:
                ax.contour(
                    x,
                    wob_t,
                    (stuck2 > 0).astype(float),
                    levels=[0.5],
                    colors="tab:orange",
                    linewidths=2,
                    linestyles="--",
                )
    if at is not None:
        ax.plot([at[0] * RPM], [at[1] / 1000.0], marker="*", ms=16, color="tab:green", mec="k", label="operating point")
        ax.legend(loc="upper left")
    ax.set_xlabel("surface speed [rpm]")
    ax.set_ylabel("weight on bit [t]")
    legend = "cyan: where the bit stops" + (
        f" from {starts[0]}; orange dashed: from {starts[1]}" if len(starts) > 1 else ""
    )
    ax.set_title(title or f"stick-slip map ({legend})")
    fig.tight_layout()
    try:
        fig.savefig(path, dpi=90)
    except OSError as err:
        raise BagError(f"{path}: cannot write: {err.strerror or err}") from None
    finally:
        plt.close(fig)
