"""Fitting the string's stiffness k, bit inertia Jb and bit damping Cb from a measured bit speed (numbers only).

The bit's equation of motion (eq. 11):  Jb·Ω̇b = k·ϕ − Cb·Ωb − Tob,  with the twist ϕ not measured.
What makes it well-posed is the breakaway: a stuck bit (Ωb = 0) breaks away when the string's torque
k·ϕ reaches the law's Tc + Ts (eq. 9-10). So from a breakaway at tb on, with the twist built from the
measured top and bit speeds, ϕ(t) = ϕ(tb) + Δθ(t), Δθ(t) = ∫_tb^t (Ωt − Ωb) ds, and k·ϕ(tb) = Tbreak,

    Jb·Ω̇b + Cb·Ωb − k·Δθ = Tbreak − Tob(t)          (Tob(t) = (Tc + Td)·sign(Ωb) while sliding)

and integrated once from tb (no derivative of a noisy speed; Ωb(tb) = 0):

    Jb·Ωb(t) + Cb·∫Ωb − k·∫Δθ = Tbreak·(t − tb) − ∫Tob                         (linear in Jb, Cb, k)

Each slip phase (breakaway to the next stick) gives its own twist reference, so drift in the integrated
speeds does not build up over the log and there is no twist offset to fit. The scale comes from the law:
while sliding forwards the right side is (Ts − Td)·(t − tb), so k, Jb and Cb are as good as μs − μd is
(a 1 % error in μs − μd is a 1 % error in all three). The breakaway instant is refined between samples by
extrapolating the bit's first rise back to zero.

Confidence intervals (95 %): a jackknife over the slip phases (leave one out: the samples within one
phase are strongly correlated), combined in quadrature with the law's own interval on μs − μd.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from drillstring_sim.core.params import DrillStringParams
from drillstring_sim.errors import ParameterError

NAMES = ("Jb", "Cb", "k")
RISE_SAMPLES = 10  # samples of the bit's first rise that place the breakaway between samples


@dataclass(frozen=True)
class BitRockLaw:
    """The law the fit takes as known: μs, μd, Tc [N·m] and the 95 % half-widths of μs and μd (NaN: unknown)."""

    mu_s: float
    mu_d: float
    cutting_torque: float
    ci_mu_s: float = 0.0
    ci_mu_d: float = 0.0

    def slip(self, g_r: float, wob_kg: np.ndarray) -> np.ndarray:
        return self.cutting_torque + g_r * self.mu_d * wob_kg

    def hold(self, g_r: float, wob_kg: float) -> float:
        return self.cutting_torque + g_r * self.mu_s * wob_kg

    def scale_ci(self) -> float:
        """Relative 95 % half-width of μs − μd (the fit's scale)."""
        span = self.mu_s - self.mu_d
        ci = math.hypot(self.ci_mu_s, self.ci_mu_d)
        return ci / span if span > 0 and math.isfinite(ci) else math.nan


@dataclass(frozen=True)
class StringFit:
    """Fitted Jb [kg·m²], Cb [N·m·s/rad], k [N·m/rad]; ``ci`` 95 % half-widths (same units), ``ci_rel`` relative."""

    Jb: float
    Cb: float
    k: float
    ci: dict[str, float]
    residual_rel: float  # RMS of the integrated equation's residual / RMS of its right side
    slips: int
    samples: int
    notes: list[str] = field(default_factory=list)

    @property
    def ci_rel(self) -> dict[str, float]:
        return {n: (self.ci[n] / abs(getattr(self, n)) if getattr(self, n) else math.inf) for n in NAMES}

    def params(self, base: DrillStringParams) -> DrillStringParams:
        """``base`` with the fitted k, Jb and Cb (a negative Cb, within its interval of 0, as 0)."""
        return base.replace(k=self.k, Jb=self.Jb, Cb=max(self.Cb, 0.0))


def _cumtrapz(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    return np.concatenate([[0.0], np.cumsum(0.5 * (y[1:] + y[:-1]) * np.diff(x))])


def _slip_windows(bit: np.ndarray, phases_idx: list[tuple[int, int]], lo: float) -> list[tuple[int, int]]:
    """(i0, i1): i0 the last sample at rest before each breakaway, i1 the end of the slide (exclusive)."""
    out = []
    for (a0, _a1), (b0, _) in zip(phases_idx[:-1], phases_idx[1:]):
        seg = bit[a0:b0]
        if seg.size < 8:
            continue
        peak = a0 + int(np.argmax(seg))
        rest = np.flatnonzero(bit[a0 : peak + 1] < lo)
        if rest.size == 0 or bit[peak] < 4 * lo:
            continue
        i0 = a0 + int(rest[-1])
        after = np.flatnonzero(bit[peak : b0 + 1] < lo)
        i1 = peak + (int(after[0]) if after.size else b0 - peak)
        if i1 - i0 >= 6:
            out.append((i0, i1))
    return out


def _breakaway_time(t: np.ndarray, bit: np.ndarray, i0: int, still: float, m: int = 16) -> float:
    """The instant the bit leaves rest: its first rise (m samples after i0, the last below the slide
    threshold; a parabola, as the rise bends with the growing twist: a line biased Cb by -5 % on the
    lab rig at 1 kHz without noise, a parabola on 4 samples doubled its scatter with noise) extrapolated back to zero,
    no earlier than
    the last sample still at rest (below ``still``) and no later than the first after i0."""
    tt, bb = t[i0 + 1 : i0 + 1 + m], bit[i0 + 1 : i0 + 1 + m]
    dt = t[i0 + 1] - t[i0]
    c2, c1, c0 = np.polyfit((tt - tt[0]) / dt, bb, 2) if tt.size >= 3 else (0.0, *np.polyfit((tt - tt[0]) / dt, bb, 1))
    s = -c0 / c1 if c1 > 0 else -1.0
    for _ in range(3):  # Newton on the parabola from the line's root
        slope = c1 + 2.0 * c2 * s
        s = s - (c0 + c1 * s + c2 * s * s) / slope if slope > 0 else s
    rest = np.flatnonzero(bit[max(i0 - 4 * m, 0) : i0 + 1] <= still)
    first = t[max(i0 - 4 * m, 0) + int(rest[-1])] if rest.size else t[max(i0 - 1, 0)]
    return float(np.clip(tt[0] + s * dt, first, t[i0 + 1] - 1e-6 * dt))


def _slip_rows(t, bit, top, wob, i0, i1, law, g_r, still) -> tuple[np.ndarray, np.ndarray]:
    """Regressors (n, 3) = (Ωb, ∫Ωb, −∫Δθ) and right side (n,) of one slide, from its breakaway on."""
    tb = _breakaway_time(t, bit, i0, still, max(3, min(RISE_SAMPLES, (i1 - i0) // 4)))
    j0 = int(np.searchsorted(t, tb, side="right"))
    ts = np.concatenate([[tb], t[j0:i1]])
    wb = np.concatenate([[0.0], bit[j0:i1]])
    wt = np.concatenate([[np.interp(tb, t[j0 - 1 : j0 + 1], top[j0 - 1 : j0 + 1])], top[j0:i1]])
    sign = np.sign(wb)
    sign[0] = 1.0  # it breaks away forwards
    tob = law.slip(g_r, np.concatenate([[wob[j0]], wob[j0:i1]])) * sign
    theta = _cumtrapz(ts, wt - wb)
    X = np.column_stack([wb, _cumtrapz(ts, wb), -_cumtrapz(ts, theta)])[1:]
    y = (law.hold(g_r, float(wob[j0])) * (ts - tb) - _cumtrapz(ts, tob))[1:]
    return X, y


def _solve(blocks: list[tuple[np.ndarray, np.ndarray]]) -> tuple[np.ndarray, float]:
    X = np.concatenate([b[0] for b in blocks])
    y = np.concatenate([b[1] for b in blocks])
    scale = np.sqrt(np.mean(X**2, axis=0))
    scale[scale == 0] = 1.0
    coef, *_ = np.linalg.lstsq(X / scale, y, rcond=None)
    coef = coef / scale
    rel = float(np.sqrt(np.mean((y - X @ coef) ** 2)) / max(np.sqrt(np.mean(y**2)), 1e-300))
    return coef, rel


def fit_string(
    t: np.ndarray,
    bit_speed: np.ndarray,
    top_speed: np.ndarray,
    wob_kg: np.ndarray,
    phases: list[tuple[float, float]],
    law: BitRockLaw,
    base: DrillStringParams,
) -> StringFit:
    """Fit Jb, Cb, k from a measured bit speed and top speed [rad/s], WOB [kg] (arrays (N,), t in s),
    the stick phases [s] (a detector's on the measured bit speed) and the bit-rock law."""
    t, bit, top, wob = (np.asarray(a, dtype=float) for a in (t, bit_speed, top_speed, wob_kg))
    ok = np.isfinite(bit) & np.isfinite(top) & np.isfinite(wob)
    if not ok.all():  # short gaps: carried over linearly (a slide across a long gap is dropped below)
        good = np.flatnonzero(ok)
        if good.size < 10:
            raise ParameterError(
                "the bit speed, top speed or WOB is missing almost everywhere: k, Jb, Cb cannot be fitted"
            )
        bit, top, wob = (np.interp(t, t[good], a[good]) for a in (bit, top, wob))
    idx = [(int(np.searchsorted(t, a)), int(np.searchsorted(t, b))) for a, b in phases]
    rest = np.concatenate([bit[a:b] for a, b in idx]) if idx else np.zeros(0)
    sigma = 1.4826 * float(np.median(np.abs(rest - np.median(rest)))) if rest.size > 10 else 0.0
    lo = max(5.0 * sigma, 0.01 * float(np.nanmean(np.abs(top))), base.Dv)
    g_r = 0.5 * base.g * base.Rbit
    windows = [w for w in _slip_windows(bit, idx, lo) if np.all(ok[w[0] : w[1]]) or np.mean(ok[w[0] : w[1]]) > 0.95]
    if len(windows) < 3:
        raise ParameterError(
            f"k, Jb, Cb need at least 3 slides from a breakaway to the next stick, got {len(windows)} "
            f"({len(phases)} stick phases)"
        )
    if law.mu_s - law.mu_d <= 0.02 * law.mu_s:
        raise ParameterError(
            f"k, Jb, Cb take their scale from mu_s - mu_d, which is {law.mu_s - law.mu_d:.3g}: too small to fit"
        )
    blocks = [_slip_rows(t, bit, top, wob, i0, i1, law, g_r, max(2.0 * sigma, base.Dv)) for i0, i1 in windows]
    coef, rel = _solve(blocks)
    jack = np.array([_solve(blocks[:i] + blocks[i + 1 :])[0] for i in range(len(blocks))])
    n = len(blocks)
    se = np.sqrt((n - 1) / n * np.sum((jack - jack.mean(axis=0)) ** 2, axis=0))
    scale = law.scale_ci()
    ci = {
        name: float(math.hypot(1.96 * se[j], (scale if math.isfinite(scale) else 0.0) * abs(coef[j])))
        for j, name in enumerate(NAMES)
    }
    notes = _notes(coef, ci, scale)
    return StringFit(
        float(coef[0]), float(coef[1]), float(coef[2]), ci, rel, n, int(sum(b[1].size for b in blocks)), notes
    )


def _notes(coef: np.ndarray, ci: dict[str, float], scale: float) -> list[str]:
    notes = []
    if not math.isfinite(scale):
        notes.append("the bit-rock law's interval on mu_s - mu_d is not known: the intervals leave the law's error out")
    if coef[0] <= 0 or coef[2] <= 0:
        notes.append(f"Jb {coef[0]:.3g} or k {coef[2]:.3g} came out <= 0: the slides do not identify the string")
    cb = coef[1]
    if cb - ci["Cb"] <= 0 or ci["Cb"] > 0.5 * abs(cb):
        notes.append(
            f"Cb is poorly identified ({cb:.3g} ± {ci['Cb']:.2g} N·m·s/rad): the viscous torque is small "
            "beside the string's and the bit's inertia over a slide"
        )
    return notes
