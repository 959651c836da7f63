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

The fit is a bounded least-squares problem (Jb, Cb, k >= 0, scipy's ``lsq_linear``), never clipped after.
Confidence intervals (95 %): a jackknife over the slip phases (leave one out: the samples within one
phase are strongly correlated), combined in quadrature with the law's own interval on μs − μd. A
parameter whose interval is wider than ``identify.LIMIT`` of its value keeps the base value and the
others are fitted again around it. What a slide measures best is its duration, about half a torsional
period π·sqrt(Jb/k), with the law's scale cancelled out: when k and Jb are not identified apart but
that half-period is, Jb is held and k is fitted with it (the file then carries the ratio the log gives).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from drillstring_observer.core.rig.identify import LIMIT, Verdict, correlated_pairs, judge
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
    """Jb [kg·m²], Cb [N·m·s/rad], k [N·m/rad] as written (a held one is the base's); ``ci`` 95 % half-widths
    (same units, NaN: held), ``verdicts`` what the log identified, ``half_period`` π·sqrt(Jb/k) [s] and its
    95 % half-width: the combination a slide measures best (the law's scale cancels out of it)."""

    Jb: float
    Cb: float
    k: float
    ci: dict[str, float]
    residual_rel: float  # RMS of the integrated equation's residual / RMS of its right side
    slips: int
    samples: int
    notes: list[str] = field(default_factory=list)
    verdicts: dict[str, Verdict] = field(default_factory=dict)
    held: tuple[str, ...] = ()
    correlated: list[tuple[str, str, float]] = field(default_factory=list)
    half_period: tuple[float, float] = (math.nan, math.nan)

    @property
    def ci_rel(self) -> dict[str, float]:
        return {n: (self.ci[n] / abs(getattr(self, n)) if getattr(self, n) else math.inf) for n in NAMES}

    def params(self, base: DrillStringParams) -> DrillStringParams:
        """``base`` with the fitted k, Jb and Cb (the held ones are ``base``'s already)."""
        return base.replace(**{n: getattr(self, n) for n in NAMES if n not in self.held})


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


def _solve(
    blocks: list[tuple[np.ndarray, np.ndarray]], free: np.ndarray, theta0: np.ndarray
) -> tuple[np.ndarray, float]:
    """θ = (Jb, Cb, k) >= 0 (bounded least squares over the ``free`` ones, the others at ``theta0``) and
    the residual's RMS relative to the right side's."""
    X = np.concatenate([b[0] for b in blocks])
    y = np.concatenate([b[1] for b in blocks])
    coef = theta0.copy()
    if free.any():
        yy = y - X[:, ~free] @ theta0[~free]
        A = X[:, free]
        scale = np.sqrt(np.mean(A**2, axis=0))
        scale[scale == 0] = 1.0
        from scipy.optimize import lsq_linear  # here: scipy.optimize is 0.2 s of every tool's start

        coef[free] = lsq_linear(A / scale, yy, bounds=(0.0, np.inf), method="bvls").x / scale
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
    force: frozenset[str] = frozenset(),
) -> StringFit:
    """Fit Jb, Cb, k from a measured bit speed and top speed [rad/s], WOB [kg] (arrays (N,), t in s),
    the stick phases [s] (a detector's on the measured bit speed) and the bit-rock law; bounded (each >= 0).
    A parameter the slides do not identify keeps ``base``'s value unless named in ``force``."""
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
    return _identify(blocks, law, base, force)


def _jackknife(blocks: list, free: np.ndarray, theta0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(covariance (3, 3), leave-one-slide-out estimates (n, 3)) of θ = (Jb, Cb, k)."""
    jack = np.array([_solve(blocks[:i] + blocks[i + 1 :], free, theta0)[0] for i in range(len(blocks))])
    n = len(blocks)
    d = jack - jack.mean(axis=0)
    return (n - 1) / n * d.T @ d, jack


def _half_period(coef: np.ndarray, jack: np.ndarray) -> tuple[float, float]:
    """π·sqrt(Jb/k) [s] and its 95 % half-width (jackknife): the law's scale cancels out of Jb/k."""

    def hp(jb, k):
        return np.pi * np.sqrt(np.where(k > 0, jb / np.where(k > 0, k, 1.0), np.inf))

    n = jack.shape[0]
    hj = hp(jack[:, 0], jack[:, 2])
    se = math.sqrt((n - 1) / n * float(np.sum((hj - hj.mean()) ** 2))) if np.all(np.isfinite(hj)) else math.inf
    return float(hp(coef[0], coef[2])), 1.96 * se


def _identify(blocks: list, law: BitRockLaw, base: DrillStringParams, force: frozenset[str]) -> StringFit:
    """Fit (Jb, Cb, k), hold what the slides do not identify at ``base``'s values and fit the rest again."""
    theta0 = np.array([base.Jb, base.Cb, base.k])
    free = np.ones(3, dtype=bool)
    scale = law.scale_ci()
    s = scale if math.isfinite(scale) else 0.0
    first: dict[str, Verdict] = {}
    notes: list[str] = []
    for rnd in range(4):  # each round holds one more: the last fit is of what is left
        coef, rel = _solve(blocks, free, theta0)
        cov, jack = _jackknife(blocks, free, theta0)
        total = cov + (s / 1.96) ** 2 * np.outer(coef * free, coef * free)
        ci = np.where(free, 1.96 * np.sqrt(np.maximum(np.diag(total), 0.0)), np.nan)
        # the law's scale, when too wide, is the reason (a correlation of the slides' would hide it)
        verdicts = judge(list(NAMES), coef, ci, coef, cov if s <= LIMIT else 0 * cov, _context(len(blocks), s))
        first = {v.name: first.get(v.name, v) for v in verdicts}
        if rnd == 0:
            half, pairs = _half_period(coef, jack), correlated_pairs(list(NAMES), cov)
        drop = [i for i, v in enumerate(verdicts) if free[i] and not v.identified and v.name not in force]
        if not drop:
            break
        free[drop] = False
    final = {v.name: (v if free[i] else first[v.name]) for i, v in enumerate(verdicts)}
    if not (free[0] and free[2]) and half[1] <= LIMIT * half[0]:
        coef, ci, rel, derived = _through_half_period(blocks, free, coef, ci, half, final, (s, theta0[1]))
        notes.append(
            f"k and Jb are not identified apart, their ratio is: the slides' half-period π·sqrt(Jb/k) is "
            f"{half[0]:.4g} s ± {100 * half[1] / half[0]:.1f} %; {derived} is set from it and the "
            f"{'Jb' if derived == 'k' else 'k'} kept at the base value"
        )
    held = tuple(n for i, n in enumerate(NAMES) if not free[i] and math.isnan(ci[i]))
    notes += _notes(coef, free, {n: float(ci[i]) for i, n in enumerate(NAMES)}, scale)
    return StringFit(
        float(coef[0]),
        float(coef[1]),
        float(coef[2]),
        {n: float(ci[i]) for i, n in enumerate(NAMES)},
        rel,
        len(blocks),
        int(sum(b[1].size for b in blocks)),
        notes,
        final,
        held,
        pairs,
        half,
    )


def _through_half_period(blocks, free, coef, ci, half, verdicts, law_scale_cb0):
    """When k or Jb is held, the other from the slides' half-period π·sqrt(Jb/k) (the ratio the log gives,
    not the compromise a fit with one of them wrong finds); Cb fitted again with both fixed."""
    coef, ci, free = coef.copy(), ci.copy(), free.copy()
    s, cb0 = law_scale_cb0
    w2 = (math.pi / half[0]) ** 2
    derived = "k" if not free[0] else "Jb"  # Jb held (or both): k = Jb·ω²; k held: Jb = k/ω²
    j = 2 if derived == "k" else 0
    coef[j] = coef[0] * w2 if derived == "k" else coef[2] / w2
    ci[j] = 2.0 * half[1] / half[0] * coef[j]  # the ratio's interval (the law's scale cancels out of it)
    verdicts[derived] = Verdict(derived, coef[j], ci[j], coef[j])
    free[[0, 2]] = False
    rel = _solve(blocks, free, coef)[1]
    if free[1]:
        coef, rel = _solve(blocks, free, coef)
        cov, _ = _jackknife(blocks, free, coef)
        ci[1] = 1.96 * math.sqrt(max(cov[1, 1] + (s / 1.96 * coef[1]) ** 2, 0.0))
        verdicts["Cb"] = judge(["Cb"], coef[1:2], ci[1:2], coef[1:2], cov[1:2, 1:2], "")[0]
        if not verdicts["Cb"].identified:  # back to the base value, and the residual with it
            coef[1], ci[1] = cb0, math.nan
            rel = _solve(blocks, np.zeros(3, dtype=bool), coef)[1]
    return coef, ci, rel, derived


def _context(slides: int, scale: float) -> str:
    """Why a parameter of the string is not identified, when no correlation explains it."""
    if scale > LIMIT:
        return f"its scale comes from the law's mu_s - mu_d, known to ±{100 * scale:.0f} % only"
    if slides < 10:
        return f"too few slides ({slides})"
    return f"the {slides} slides do not agree on it"


def _notes(coef: np.ndarray, free: np.ndarray, ci: dict[str, float], scale: float) -> list[str]:
    notes = []
    if not math.isfinite(scale):
        notes.append("the bit-rock law's interval on mu_s - mu_d is not known: the intervals leave the law's error out")
    for i, n in enumerate(NAMES):
        if free[i] and coef[i] <= 0:
            notes.append(f"{n} reached its bound 0: the slides do not identify it")
    cb = coef[1]
    if free[1] and (cb - ci["Cb"] <= 0 or ci["Cb"] > 0.5 * abs(cb)):
        notes.append(
            f"Cb is poorly identified ({cb:.3g} ± {ci['Cb']:.2g} N·m·s/rad): the viscous torque is small "
            "beside the string's and the bit's inertia over a slide"
        )
    return notes
