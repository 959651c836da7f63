"""Fitting the rig's bit-rock law (eq. 7-10) from a log: μs, μd and the cutting torque (numbers only).

The law: sliding, Tob = (Tc + ½·WOB·g·μd·Rbit)·sign(Ωb); stuck, the bit holds until the string's
torque reaches Tc + ½·WOB·g·μs·Rbit and breaks away. So, from torque-on-bit, bit speed and WOB
(measured downhole, or the observer's estimates):

* every sliding sample (|Ωb| above ``slide_fraction`` of the mean surface speed, away from the
  stick edges) gives  Tob·sign(Ωb) = Tc + a_d·WOB  with a_d = ½·g·μd·Rbit;
* every breakaway (the largest |Tob| in a stick phase, at its end) gives  Tob = Tc + a_s·WOB;
* both lines share Tc: one least-squares fit of (Tc, a_d, a_s) over all of them, weighted so the
  few breakaways count as much as the many sliding samples. With WOB in steps (or varying by more
  than ``wob_spread`` of its mean) the three are separable; with one WOB level Tc cannot be told
  apart from the WOB-proportional part: Tc is then held at the given parameters' cutting torque,
  only μs and μd are fitted, and the result says so.

Confidence intervals are ±1.96 standard errors from the residual variance of each line (sliding
samples are strongly correlated in time, so their count is taken as one per stick-slip cycle).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from drillstring_sim.core.params import DrillStringParams
from drillstring_sim.errors import ParameterError


@dataclass(frozen=True)
class CalibrationConfig:
    slide_fraction: float = 0.3  # |Ωb| above this × mean surface speed: sliding
    edge_periods: float = 0.1  # sliding samples this close to a stick edge are left out (the breakaway jump)
    wob_spread: float = 0.02  # std/mean of the WOB below this: one level


@dataclass(frozen=True)
class Calibration:
    """The fitted law; ``ci`` are half-widths of 95 % intervals; ``notes`` say what could not be told."""

    mu_s: float
    mu_d: float
    cutting_torque: float  # N·m
    ci: dict[str, float]
    residual_rms: dict[str, float]  # N·m: sliding samples, breakaways
    breakaways: int
    sliding_samples: int
    wob_levels: str
    notes: list[str] = field(default_factory=list)

    def params(self, base: DrillStringParams) -> DrillStringParams:
        """``base`` with the fitted μs, μd and the specific energy that gives the fitted Tc."""
        eps = 2.0 * self.cutting_torque / (base.Rbit**2 * base.depth_of_cut) if base.depth_of_cut > 0 else base.epsilon
        return base.replace(mu_s=self.mu_s, mu_d=min(self.mu_d, self.mu_s), epsilon=max(eps, 0.0))


def _breakaways(
    t: np.ndarray, tob: np.ndarray, wob: np.ndarray, phases: list[tuple[float, float]]
) -> tuple[np.ndarray, np.ndarray]:
    """(WOB, |Tob|) at the largest |Tob| of each stick phase (its end: the string's torque at breakaway)."""
    ws, ys = [], []
    for a, b in phases:
        i, j = np.searchsorted(t, a), np.searchsorted(t, b, side="right")
        if j - i < 2:
            continue
        k = i + int(np.nanargmax(np.abs(tob[i:j])))
        if np.isfinite(tob[k]) and np.isfinite(wob[k]):
            ws.append(wob[k])
            ys.append(abs(tob[k]))
    return np.array(ws), np.array(ys)


def _sliding(t, bit, tob, wob, surface, phases, period, cfg) -> tuple[np.ndarray, np.ndarray]:
    """(WOB, Tob·sign(Ωb)) of the sliding samples away from the stick edges."""
    ok = np.isfinite(bit) & np.isfinite(tob) & np.isfinite(wob)
    ok &= np.abs(bit) > cfg.slide_fraction * np.nanmean(np.abs(surface))
    margin = cfg.edge_periods * period if math.isfinite(period) else 0.0
    edges = np.sort(np.array([e for p in phases for e in p]))
    if edges.size and margin > 0:
        i = np.searchsorted(edges, t)
        dist = np.minimum(
            np.abs(t - edges[np.clip(i - 1, 0, edges.size - 1)]), np.abs(edges[np.clip(i, 0, edges.size - 1)] - t)
        )
        ok &= dist >= margin
    return wob[ok], tob[ok] * np.sign(bit[ok])


def _design(
    wb: np.ndarray, wsl: np.ndarray, allw: np.ndarray, spread: float, base: DrillStringParams, cfg: CalibrationConfig
) -> tuple[np.ndarray, str, list[str]]:
    """The least-squares design matrix over the breakaways' WOB ``wb`` then the sliding samples' ``wsl``
    (columns Tc, a_d, a_s; without Tc for one WOB level: ``spread`` below ``cfg.wob_spread``), what the
    WOB levels let be told and the notes."""
    notes: list[str] = []
    if spread >= cfg.wob_spread:
        X = np.zeros((wb.size + wsl.size, 3))
        X[:, 0] = 1.0
        X[: wb.size, 2] = wb
        X[wb.size :, 1] = wsl
        levels = f"WOB varies ({100 * spread:.0f} % of its mean): Tc separated from the WOB-proportional part"
    else:
        X = np.zeros((wb.size + wsl.size, 2))
        X[: wb.size, 1] = wb
        X[wb.size :, 0] = wsl
        levels = f"one WOB level ({np.mean(allw):.0f} kg): Tc held at the parameters' {base.cutting_torque:.0f} N·m"
        notes.append(
            "with one WOB level the cutting torque cannot be told apart from the WOB-proportional friction: "
            "Tc is held at the parameters' value and only μs and μd are fitted; log several WOB levels to fit it"
        )
    return X, levels, notes


def _standard_errors(
    X: np.ndarray, res: np.ndarray, n_break: int, n_slide: int, cycles: int
) -> tuple[float, float, np.ndarray]:
    """(rms of the breakaways' residuals, of the sliding samples', the coefficients' standard errors) of the
    fit of design ``X`` with residuals ``res`` (the first ``n_break`` the breakaways', then ``n_slide``)."""
    rms_b = float(np.sqrt(np.mean(res[:n_break] ** 2)))
    rms_s = float(np.sqrt(np.mean(res[n_break:] ** 2)))
    # covariance: each line's residual variance, the sliding samples counted once per cycle
    n_eff = np.concatenate([np.full(n_break, 1.0), np.full(n_slide, cycles / n_slide)])
    var = np.where(np.arange(res.size) < n_break, rms_b**2, rms_s**2)
    info = (X * (n_eff / var)[:, None]).T @ X
    cov = np.linalg.pinv(info)
    se = np.sqrt(np.maximum(np.diag(cov), 0.0))
    return rms_b, rms_s, se


def fit_bit_rock(
    t: np.ndarray,
    bit_speed: np.ndarray,
    tob: np.ndarray,
    wob_kg: np.ndarray,
    surface_speed: np.ndarray,
    phases: list[tuple[float, float]],
    period: float,
    base: DrillStringParams,
    cfg: CalibrationConfig | None = None,
) -> Calibration:
    """Fit μs, μd and Tc; arrays (N,) in SI (t in s), ``phases`` the detector's stick phases (s)."""
    cfg = cfg or CalibrationConfig()
    g_r = 0.5 * base.g * base.Rbit
    wb, yb = _breakaways(t, tob, wob_kg, phases)
    wsl, ysl = _sliding(t, bit_speed, tob, wob_kg, surface_speed, phases, period, cfg)
    if wb.size < 3 or wsl.size < 10:
        raise ParameterError(
            f"not enough stick-slip to fit the bit-rock law: {wb.size} breakaways, {wsl.size} sliding samples "
            "(need >= 3 and >= 10)"
        )
    allw = np.concatenate([wb, wsl])
    spread = float(np.std(allw) / max(np.mean(allw), 1e-9))
    cycles = max(wb.size, 1)
    # weights: the breakaways and the sliding samples count as much as each other
    wt = np.concatenate([np.full(wb.size, 1.0 / wb.size), np.full(wsl.size, 1.0 / wsl.size)])
    X, levels, notes = _design(wb, wsl, allw, spread, base, cfg)
    y = np.concatenate([yb, ysl]) - (0.0 if X.shape[1] == 3 else base.cutting_torque)
    sw = np.sqrt(wt)
    coef, *_ = np.linalg.lstsq(X * sw[:, None], y * sw, rcond=None)
    res = y - X @ coef
    rms_b, rms_s, se = _standard_errors(X, res, wb.size, wsl.size, cycles)
    if X.shape[1] == 3:
        tc, ad, as_ = coef
        ci = {"cutting_torque": 1.96 * se[0], "mu_d": 1.96 * se[1] / g_r, "mu_s": 1.96 * se[2] / g_r}
    else:
        tc, (ad, as_) = base.cutting_torque, coef
        ci = {"cutting_torque": math.nan, "mu_d": 1.96 * se[0] / g_r, "mu_s": 1.96 * se[1] / g_r}
    return Calibration(
        float(as_ / g_r),
        float(ad / g_r),
        float(tc),
        {k: float(v) for k, v in ci.items()},
        {"sliding": rms_s, "breakaway": rms_b},
        int(wb.size),
        int(wsl.size),
        levels,
        notes,
    )
