"""The calibration's files: the fitted parameters YAML and calibration.png (file adapter)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import yaml

from drillstring_observer.core.rig import NAMES, Calibration, StringFit
from drillstring_sim.core.params import DrillStringParams
from drillstring_sim.errors import BagError


def string_lines(fit: StringFit | None, why_not: str) -> list[str]:
    """Comment lines on k, Jb and Cb: fitted (values, 95 % intervals, residual) or why they were not."""
    if fit is None:
        return [f"# k, Jb, Cb not fitted (the given parameters' values): {why_not}"]
    vals = ", ".join(f"{n} {getattr(fit, n):.5g} ± {fit.ci[n]:.3g} ({100 * fit.ci_rel[n]:.1f} %)" for n in NAMES)
    return [
        f"# string fitted from the measured bit speed over {fit.slips} slides: {vals}",
        f"# string fit residual: {100 * fit.residual_rel:.2f} % of the integrated bit equation's right side",
    ]


def write_params_yaml(
    cal: Calibration, params: DrillStringParams, path: Path, log: str, extra: list[str] | None = None
) -> None:
    """A parameters file every tool takes through ``--params``: all fields, the fitted ones with
    their 95 % intervals and the fit's residual as comments (``extra``: more comment lines)."""

    def ci(name: str) -> str:
        v = cal.ci.get(name, math.nan)
        return "not fitted (held)" if not math.isfinite(v) else f"± {v:.3g}"

    lines = [
        f"# Bit-rock law fitted by drillstring_calibrate from {log}",
        f"# {cal.wob_levels}; {cal.breakaways} breakaways, {cal.sliding_samples} sliding samples",
        f"# residual RMS: sliding {cal.residual_rms['sliding']:.3g} N·m, breakaways "
        f"{cal.residual_rms['breakaway']:.3g} N·m",
        f"# fitted: mu_s {cal.mu_s:.4f} {ci('mu_s')}, mu_d {cal.mu_d:.4f} {ci('mu_d')}, "
        f"cutting torque {cal.cutting_torque:.4g} N·m {ci('cutting_torque')} (as epsilon at the given depth_of_cut)",
    ]
    lines += [f"# note: {n}" for n in cal.notes] + list(extra or [])
    body = yaml.safe_dump(params.as_dict(), sort_keys=False)
    try:
        path.write_text("\n".join(lines) + "\n" + body)
    except OSError as err:
        raise BagError(f"{path}: cannot write: {err.strerror or err}") from None


def draw_calibration(
    bit: np.ndarray, tob: np.ndarray, wob_kg: np.ndarray, cal: Calibration, params: DrillStringParams, path: Path
) -> None:
    """calibration.png: torque-on-bit against bit speed (the hysteresis plot), the fitted law over it."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = np.isfinite(bit) & np.isfinite(tob)
    step = max(1, int(ok.sum() // 20000))
    fig, ax = plt.subplots(figsize=(9, 6))
    sc = ax.scatter(
        bit[ok][::step], tob[ok][::step] / 1000.0, c=wob_kg[ok][::step] / 1000.0, s=2, cmap="viridis", alpha=0.5
    )
    fig.colorbar(sc, ax=ax, label="weight on bit [t]")
    g_r = 0.5 * params.g * params.Rbit
    top = np.nanpercentile(np.abs(bit[ok]), 99.5) if ok.any() else 1.0
    for w in np.unique(np.round(wob_kg[ok] / 1000.0, 0)) * 1000.0:
        slide = cal.cutting_torque + g_r * cal.mu_d * w
        hold = cal.cutting_torque + g_r * cal.mu_s * w
        ax.plot([0.02 * top, top], [slide / 1000.0] * 2, color="tab:red", lw=1.5)
        ax.plot([0.0, 0.0], [0.0, hold / 1000.0], color="tab:red", lw=2.5)
        ax.plot([0.0], [hold / 1000.0], marker="v", color="tab:red")
        ax.annotate(f"{w / 1000:.0f} t", (top, slide / 1000.0), fontsize=8, va="bottom", ha="right", color="tab:red")
    ax.set_xlabel("bit speed [rad/s]")
    ax.set_ylabel("torque-on-bit [kN·m]")
    ax.set_title(f"fitted law (red): μs {cal.mu_s:.3f}, μd {cal.mu_d:.3f}, Tc {cal.cutting_torque / 1000:.2f} kN·m")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    try:
        fig.savefig(path, dpi=90)
    except OSError as err:
        raise BagError(f"{path}: cannot write: {err.strerror or err}") from None
    finally:
        plt.close(fig)
