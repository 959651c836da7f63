"""Fitting the rig's bit-rock law (eq. 7-10) from a log: μs, μd and the cutting torque (numbers only).

The law: sliding, Tob = (Tc + ½·WOB·g·μd·Rbit)·sign(Ωb); stuck, the bit holds until the string's
torque reaches Tc + ½·WOB·g·μs·Rbit and breaks away. So, from torque-on-bit, bit speed and WOB
(measured downhole, or the observer's estimates):

* every sliding sample (|Ωb| above ``slide_fraction`` of the mean surface speed, away from the
  stick edges) gives  Tob·sign(Ωb) = Tc + a_d·WOB  with a_d = ½·g·μd·Rbit;
* every breakaway (the largest |Tob| in a stick phase, at its end) gives  Tob = Tc + a_s·WOB;
* both lines share Tc: one least-squares fit over all of them, weighted so the few breakaways count
  as much as the many sliding samples, in the parameters (Tc, a_d, δ) with a_s = a_d + δ. The rig's
  bounds are bounds on these (Tc >= 0, μd >= 0, μs − μd >= 0), so the fit is a bounded least-squares
  problem (scipy's ``lsq_linear``), solved with them, never clipped after: the law written is the law fitted.
* What the log does not identify (``identify.judge``: a 95 % interval wider than ``LIMIT`` of the
  value, the cutting torque's against the slip torque it is part of) keeps the base parameters' value,
  and the rest is fitted again around it; μs and μd are held as a pair. With one WOB level (its spread
  below ``wob_spread`` of its mean) Tc cannot be told apart from the WOB-proportional part: it is held
  from the start, and the result says so.

Confidence intervals are ±1.96 standard errors from the residual variance of each line (sliding
samples are strongly correlated in time, so their count is taken as one per stick-slip cycle).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.special import stdtrit  # Student's t quantiles, without scipy.stats's import

from drillstring_observer.core.rig.identify import Verdict, correlated_pairs, judge
from drillstring_sim.core.params import DrillStringParams
from drillstring_sim.errors import ParameterError


@dataclass(frozen=True)
class CalibrationConfig:
    slide_fraction: float = 0.3  # |Ωb| above this × mean surface speed: sliding
    edge_periods: float = 0.1  # sliding samples this close to a stick edge are left out (the breakaway jump)
    wob_spread: float = 0.02  # std/mean of the WOB below this: one level


OUTLIER = 4.0  # a breakaway this many robust standard deviations off the first fit is left out
LAW = ("cutting_torque", "mu_d", "mu_s")  # the law's parameters, in the order of the fit's (Tc, a_d, δ)


@dataclass(frozen=True)
class Calibration:
    """The fitted law; ``ci`` are half-widths of 95 % intervals (NaN: held); ``verdicts`` say, per parameter,
    what the log identified; ``held`` were kept at the base's values; ``notes`` say what could not be told."""

    mu_s: float
    mu_d: float
    cutting_torque: float  # N·m
    ci: dict[str, float]
    residual_rms: dict[str, float]  # N·m: sliding samples, breakaways
    breakaways: int
    sliding_samples: int
    wob_levels: str
    notes: list[str] = field(default_factory=list)
    verdicts: dict[str, Verdict] = field(default_factory=dict)
    held: tuple[str, ...] = ()
    correlated: list[tuple[str, str, float]] = field(default_factory=list)
    mean_wob: float = math.nan  # kg, of the fitted samples

    def slip_torque(self, g_r: float, wob_kg: float | None = None) -> float:
        """Tc + ½·g·μd·Rbit·WOB [N·m] (``g_r`` = ½·g·Rbit), at the fitted samples' mean WOB by default."""
        return self.cutting_torque + g_r * self.mu_d * (self.mean_wob if wob_kg is None else wob_kg)

    def breakaway_torque(self, g_r: float, wob_kg: float | None = None) -> float:
        return self.cutting_torque + g_r * self.mu_s * (self.mean_wob if wob_kg is None else wob_kg)

    def params(self, base: DrillStringParams) -> DrillStringParams:
        """``base`` with the fitted μs, μd and the specific energy that gives the fitted Tc (no clipping:
        the fit is bounded, so the file holds the law the fit reports)."""
        eps = base.epsilon
        if "cutting_torque" not in self.held and base.depth_of_cut > 0:
            eps = 2.0 * self.cutting_torque / (base.Rbit**2 * base.depth_of_cut)
        return base.replace(mu_s=self.mu_s, mu_d=self.mu_d, epsilon=eps)


def breakaway_points(
    t: np.ndarray, tob: np.ndarray, wob: np.ndarray, phases: list[tuple[float, float]]
) -> tuple[np.ndarray, np.ndarray]:
    """(WOB, |Tob|) at the largest |Tob| of each stick phase (its end: the string's torque at breakaway),
    looked for up to a tenth of the median spacing of the phases past the phase's end (a detector ends a
    phase from the bit speed, a sample or a few before or after the torque peaks), and not past the next phase."""
    ws, ys = [], []
    starts = [a for a, _ in phases]
    reach = 0.1 * float(np.median(np.diff(starts))) if len(starts) >= 2 else 0.0
    for n, (a, b) in enumerate(phases):
        if t.size and b >= t[-1]:  # cut by the log's end: the bit had not broken away yet
            continue
        stop = min(b + reach, starts[n + 1]) if n + 1 < len(starts) else b + reach
        i, j = np.searchsorted(t, a), np.searchsorted(t, stop, side="right")
        if j - i < 2:
            continue
        k = i + int(np.nanargmax(np.abs(tob[i:j])))
        if np.isfinite(tob[k]) and np.isfinite(wob[k]):
            ws.append(wob[k])
            ys.append(abs(tob[k]))
    return np.array(ws), np.array(ys)


def sliding_points(t, bit, tob, wob, surface, phases, period, cfg) -> tuple[np.ndarray, np.ndarray]:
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


def _design(wb: np.ndarray, wsl: np.ndarray) -> np.ndarray:
    """Design over the breakaways' WOB ``wb`` then the sliding samples' ``wsl``; columns (Tc, a_d, δ):
    a breakaway is Tc + (a_d + δ)·WOB, a sliding sample Tc + a_d·WOB. Every column is >= 0 in the rig,
    so μd <= μs is δ >= 0: one bound per column, no constraint between them."""
    X = np.zeros((wb.size + wsl.size, 3))
    X[:, 0] = 1.0
    X[: wb.size, 1] = wb
    X[: wb.size, 2] = wb
    X[wb.size :, 1] = wsl
    return X


def _bounded(X: np.ndarray, y: np.ndarray, wt: np.ndarray, free: np.ndarray, theta0: np.ndarray) -> np.ndarray:
    """θ >= 0 minimising Σ wt·(y − X·θ)² over the ``free`` columns, the others at ``theta0``."""
    theta = theta0.copy()
    if not free.any():
        return theta
    yy = y - X[:, ~free] @ theta0[~free]
    sw = np.sqrt(wt)
    A = X[:, free] * sw[:, None]
    scale = np.sqrt(np.mean(A**2, axis=0))
    scale[scale == 0] = 1.0
    from scipy.optimize import lsq_linear  # here: scipy.optimize is 0.2 s of every tool's start

    sol = lsq_linear(A / scale, yy * sw, bounds=(0.0, np.inf), method="bvls")
    theta[free] = sol.x / scale
    return theta


def _covariance(
    X: np.ndarray, res: np.ndarray, free: np.ndarray, n_break: int, cycles: int
) -> tuple[np.ndarray, float]:
    """The covariance (3, 3) of (Tc, a_d, δ) (zero rows for the held) and the 95 % quantile to scale its
    standard errors with: each line's residual variance over its degrees of freedom (the sliding samples
    counted once per cycle: they are strongly correlated in time), Student's t over what is left of
    the breakaways and the cycles once the free parameters are taken (a short log's few breakaways fit a
    line almost exactly: its residuals alone would promise a narrow interval)."""
    n_slide = res.size - n_break
    p = int(free.sum())
    dof_b, dof_s = max(n_break - (1 if free[2] else 0), 1), max(cycles - p + (1 if free[2] else 0), 1)
    var_b = float(np.sum(res[:n_break] ** 2)) / dof_b
    var_s = float(np.mean(res[n_break:] ** 2)) * cycles / dof_s
    n_eff = np.concatenate([np.full(n_break, 1.0), np.full(n_slide, cycles / n_slide)])
    var = np.maximum(np.where(np.arange(res.size) < n_break, var_b, var_s), 1e-300)
    cov = np.zeros((3, 3))
    if p:
        Xf = X[:, free]
        cov[np.ix_(free, free)] = np.linalg.pinv((Xf * (n_eff / var)[:, None]).T @ Xf)
    return cov, float(stdtrit(max(n_break + cycles - p, 1), 0.975))


def _law_verdicts(theta, cov, q, g_r, mean_wob, n_break, spread) -> tuple[np.ndarray, list[Verdict], np.ndarray]:
    """(Tc, μd, μs), their verdicts and covariance from (Tc, a_d, δ) and its covariance."""
    J = np.array([[1.0, 0.0, 0.0], [0.0, 1.0 / g_r, 0.0], [0.0, 1.0 / g_r, 1.0 / g_r]])
    p, cp = J @ theta, J @ cov @ J.T
    ci = q * np.sqrt(np.maximum(np.diag(cp), 0.0))
    scales = np.array([p[0] + g_r * p[1] * mean_wob, p[1], p[2]])  # Tc: against the slip torque it is part of
    context = (
        f"too few breakaways ({n_break})"
        if n_break < 10
        else f"the WOB varies {100 * spread:.0f} % of its mean, too little to separate it"
    )
    return p, judge(list(LAW), p, ci, scales, cp, context), cp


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
    force: frozenset[str] = frozenset(),
) -> Calibration:
    """Fit μs, μd and Tc (bounded: Tc >= 0, 0 <= μd <= μs); arrays (N,) in SI (t in s), ``phases`` the
    detector's stick phases (s). A parameter the log does not identify keeps ``base``'s value (and the
    others are fitted again around it) unless it is named in ``force``."""
    cfg = cfg or CalibrationConfig()
    g_r = 0.5 * base.g * base.Rbit
    wb, yb = breakaway_points(t, tob, wob_kg, phases)
    wsl, ysl = sliding_points(t, bit_speed, tob, wob_kg, surface_speed, phases, period, cfg)
    if wb.size < 3 or wsl.size < 10:
        raise ParameterError(
            f"not enough stick-slip to fit the bit-rock law: {wb.size} breakaways, {wsl.size} sliding samples "
            "(need >= 3 and >= 10)"
        )
    allw = np.concatenate([wb, wsl])
    mean_wob = float(np.mean(allw))
    spread = float(np.std(allw) / max(mean_wob, 1e-9))
    # weights: the breakaways and the sliding samples count as much as each other
    wt = np.concatenate([np.full(wb.size, 1.0 / wb.size), np.full(wsl.size, 1.0 / wsl.size)])
    theta0 = np.array([base.cutting_torque, g_r * base.mu_d, g_r * (base.mu_s - base.mu_d)])
    wb, yb = _trim(wb, yb, _bounded(_design(wb, wsl), np.concatenate([yb, ysl]), wt, np.ones(3, bool), theta0))
    wt = np.concatenate([np.full(wb.size, 1.0 / wb.size), np.full(wsl.size, 1.0 / wsl.size)])
    X, y = _design(wb, wsl), np.concatenate([yb, ysl])
    free = np.ones(3, dtype=bool)
    notes, levels = _levels(spread, mean_wob, base, cfg, free)
    first: dict[str, Verdict] = {}
    if not free[0]:
        first["cutting_torque"] = Verdict("cutting_torque", base.cutting_torque, math.nan, 1.0, levels)
    for _ in range(4):  # fit, hold what is not identified, fit the rest again (each round holds one more)
        theta = _bounded(X, y, wt, free, theta0)
        cov, q = _covariance(X, y - X @ theta, free, wb.size, max(wb.size, 1))
        p, verdicts, cp = _law_verdicts(theta, cov, q, g_r, mean_wob, wb.size, spread)
        first = {v.name: first.get(v.name, v) for v in verdicts}
        drop = [i for i, v in enumerate(verdicts) if free[i] and not v.identified and v.name not in force]
        if not drop:
            break
        free[drop] = False
        if 1 in drop or 2 in drop:  # μd and μs are held as a pair (μd <= μs stays the base's)
            free[1:] = False
    final = {v.name: (v if free[i] else first[v.name]) for i, v in enumerate(verdicts)}
    return _calibration(p, q * q * cp, free, final, X, y - X @ theta, wb.size, levels, notes, mean_wob)


def _trim(wb: np.ndarray, yb: np.ndarray, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The breakaways without the outliers of a first fit ``theta``: a residual more than ``OUTLIER``
    robust standard deviations (1.4826·MAD) from the median (a WOB step at the breakaway, a stop that
    did not end in one) would pull the line; at most a tenth of them are dropped."""
    res = yb - theta[0] - (theta[1] + theta[2]) * wb
    dev = np.abs(res - np.median(res))
    sigma = max(1.4826 * float(np.median(dev)), 1e-9 * float(np.median(np.abs(yb))))
    worst = np.argsort(dev)[::-1][: wb.size // 10]
    drop = worst[dev[worst] > OUTLIER * sigma]
    keep = np.ones(wb.size, dtype=bool)
    keep[drop] = False
    return wb[keep], yb[keep]


def _levels(spread, mean_wob, base, cfg, free) -> tuple[list[str], str]:
    """Notes and the WOB levels' line; with one WOB level (or no depth of cut to carry it) Tc is held."""
    if spread >= cfg.wob_spread and base.depth_of_cut > 0:
        return [], f"WOB varies ({100 * spread:.0f} % of its mean): Tc separated from the WOB-proportional part"
    free[0] = False
    note = (
        "with one WOB level the cutting torque cannot be told apart from the WOB-proportional friction: "
        "Tc is held at the parameters' value and only μs and μd are fitted; log several WOB levels to fit it"
        if base.depth_of_cut > 0
        else "the base parameters' depth_of_cut is 0, so no cutting torque can be written: Tc is held at 0"
    )
    return [note], f"one WOB level ({mean_wob:.4g} kg): Tc held at the parameters' {base.cutting_torque:.4g} N·m"


def _calibration(p, cp, free, verdicts, X, res, n_break, levels, notes, mean_wob) -> Calibration:
    """``cp``: the covariance scaled to the 95 % half-widths squared."""
    ci = np.sqrt(np.maximum(np.diag(cp), 0.0))
    n_slide = res.size - n_break
    rms = {
        "sliding": float(np.sqrt(np.mean(res[n_break:] ** 2))),
        "breakaway": float(np.sqrt(np.mean(res[:n_break] ** 2))),
    }
    held = tuple(n for i, n in enumerate(LAW) if not free[i])
    return Calibration(
        float(p[2]),
        float(p[1]),
        float(p[0]),
        {n: (float(ci[i]) if free[i] else math.nan) for i, n in enumerate(LAW)},
        rms,
        int(n_break),
        int(n_slide),
        levels,
        notes,
        verdicts,
        held,
        correlated_pairs([n for i, n in enumerate(LAW) if free[i]], cp[np.ix_(free, free)]),
        mean_wob,
    )
