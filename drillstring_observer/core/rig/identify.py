"""What a log identifies: a fitted parameter whose 95 % interval is wider than ``LIMIT`` of its scale is
*not identified*, and keeps its base value (numbers only).

The scale of a parameter is its value, except for a part that may be zero (the cutting torque): its
interval is taken relative to the torque it is part of (the slip torque), so a cutting torque of 0 ± 0.02
N·m under a 7 N·m slip torque is identified (as ≈ 0), one of 0.3 ± 2 N·m is not. The reason given is the
first that applies: a pair whose estimates are correlated beyond ``CORRELATED`` (the log tells only
their combination), else the fit's own context (too few slides, no WOB excitation).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

LIMIT = 0.25  # a 95 % half-width above this share of the parameter's scale: not identified
CORRELATED = 0.9  # |correlation| of two estimates above this: the log tells their combination only


@dataclass(frozen=True)
class Verdict:
    """One parameter: its fitted value, 95 % half-width, the scale the limit applies to, and why it is
    not identified (``""``: identified)."""

    name: str
    value: float
    ci: float
    scale: float
    why: str = ""

    @property
    def rel(self) -> float:
        return self.ci / abs(self.scale) if self.scale and math.isfinite(self.ci) else math.inf

    @property
    def identified(self) -> bool:
        return not self.why

    def text(self) -> str:
        """``not identified from this log (±215 %): why`` or ``± 3.1 %``."""
        pct = f"±{100 * self.rel:.0f} %" if math.isfinite(self.rel) else "no interval"
        if not self.why:
            return f"± {100 * self.rel:.1f} %"
        return f"not identified from this log ({pct}, limit ±{100 * LIMIT:.0f} %): {self.why}"


def correlations(cov: np.ndarray) -> np.ndarray:
    """The correlation matrix of a covariance (0 where a variance is 0)."""
    sd = np.sqrt(np.maximum(np.diag(cov), 0.0))
    with np.errstate(invalid="ignore", divide="ignore"):
        c = cov / np.outer(sd, sd)
    return np.where(np.isfinite(c), c, 0.0)


def correlated_pairs(names: list[str], cov: np.ndarray, limit: float = CORRELATED) -> list[tuple[str, str, float]]:
    """(a, b, ρ) of every pair of estimates correlated beyond ``limit``."""
    rho = correlations(cov)
    return [
        (names[i], names[j], float(rho[i, j]))
        for i in range(len(names))
        for j in range(i + 1, len(names))
        if abs(rho[i, j]) > limit
    ]


def judge(
    names: list[str],
    values: np.ndarray,
    ci: np.ndarray,
    scales: np.ndarray,
    cov: np.ndarray,
    context: str,
    limit: float = LIMIT,
) -> list[Verdict]:
    """One verdict per parameter: identified when its half-width is at most ``limit`` of its scale."""
    pairs = correlated_pairs(names, cov)
    out = []
    for i, name in enumerate(names):
        v = Verdict(name, float(values[i]), float(ci[i]), float(scales[i]))
        if v.rel > limit:
            partner = [(b if a == name else a, r) for a, b, r in pairs if name in (a, b)]
            why = f"correlated with {partner[0][0]} (ρ {partner[0][1]:+.2f})" if partner else context
            v = Verdict(name, v.value, v.ci, v.scale, why or "its interval is wider than the limit")
        out.append(v)
    return out
