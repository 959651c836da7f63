"""An n-element lumped torsional string from the drill-string geometry (the paper's Appendix formulas per element).

Nodes 0..n: node 0 is the top (motor and gearbox inertia Jm plus half of the first pipe element), nodes
1..n-1 the pipe between elements, node n the bottom-hole assembly (the collars as one rigid body, as the
paper takes them, plus half of the last pipe element). Element j (between nodes j and j+1) is a pipe
segment of length Δx = Lp/n with

    inertia  Jp·Δx/Lp = ½ρπ(Rp⁴−rp⁴)·Δx     (half to each end node: a lumped-mass string)
    stiffness G·I/Δx,  I = π(Rp⁴−rp⁴)/2
    damping  Cp·Δx/Lp, Cp = 120·η·Rh²·Rp²/(Rh²−Rp²)·Lp  (half to each end node; the mud drag on the pipe)

The motor damping Cm sits on node 0 and the collars' mud drag Cc on node n. The sum over the nodes of the
inertias is Jm + Jp + Jc; the two-inertia model (Jt = Jm + Jp/3, Jb = Jc + Jp/3, k = G·I/Lp) is its one-mode
reduction. Optional Coulomb friction of the string on the borehole wall (``wall_friction``, N·m per m of pipe,
where the paper is silent: the side force of an inclined well times the pipe radius) acts on the pipe nodes
1..n-1 in proportion to their length.

The continuous string (n → ∞) has the wave speed c = √(G/ρ), the travel time τ = Lp/c and the impedance
Z = I·√(G·ρ) [N·m·s/rad]; with a fixed top its natural frequencies ω solve (ωτ)·tan(ωτ) = Jp/Jc.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import eigh

from drillstring_sim.core.params import Geometry
from drillstring_sim.errors import ParameterError

LUMPED_SHARE = 0.02  # τ / first period up to which the two-inertia model stands for the string (estimators, map)


@dataclass(frozen=True)
class StringModel:
    """The lumped string: node inertias J (n+1,) [kg·m²], element stiffnesses k (n,) [N·m/rad], node viscous
    dampings c (n+1,) [N·m·s/rad] and node wall-friction torques f (n+1,) [N·m]; the geometry it came from."""

    geometry: Geometry
    J: np.ndarray
    k: np.ndarray
    c: np.ndarray
    f: np.ndarray

    @property
    def elements(self) -> int:
        return int(self.k.size)

    @property
    def wave_speed(self) -> float:
        return wave_speed(self.geometry)

    @property
    def travel_time(self) -> float:
        return travel_time(self.geometry)

    @property
    def impedance(self) -> float:
        return impedance(self.geometry)

    def natural_frequencies(self, count: int = 3, fixed_top: bool = True) -> np.ndarray:
        """The lowest ``count`` undamped natural frequencies [rad/s] of the lumped string (top node held, or
        free: then the first is the rigid-body 0)."""
        n = self.elements
        K = np.zeros((n + 1, n + 1))
        idx = np.arange(n)
        K[idx, idx] += self.k
        K[idx + 1, idx + 1] += self.k
        K[idx, idx + 1] -= self.k
        K[idx + 1, idx] -= self.k
        lo = 1 if fixed_top else 0
        w2 = eigh(K[lo:, lo:], np.diag(self.J[lo:]), eigvals_only=True, subset_by_index=[0, count - 1])
        return np.sqrt(np.clip(w2, 0.0, None))


def pipe_polar(g: Geometry) -> float:
    """Polar second moment of the pipe's section I = π(Rp⁴−rp⁴)/2 [m⁴]."""
    return math.pi * (g.Rp**4 - g.rp**4) / 2.0


def wave_speed(g: Geometry) -> float:
    """Torsional wave speed c = √(G/ρ) [m/s]."""
    return math.sqrt(g.G / g.rho)


def travel_time(g: Geometry) -> float:
    """Time a torsional wave takes down the pipe τ = Lp/c [s]."""
    return g.Lp / wave_speed(g)


def impedance(g: Geometry) -> float:
    """The pipe's torsional impedance Z = I·√(G·ρ) [N·m·s/rad]: torque = Z·speed in a one-way wave."""
    return pipe_polar(g) * math.sqrt(g.G * g.rho)


def pipe_inertia(g: Geometry) -> float:
    """Jp = ½ρπ(Rp⁴−rp⁴)Lp [kg·m²]."""
    return g.rho * pipe_polar(g) * g.Lp


def collar_inertia(g: Geometry) -> float:
    """Jc = ½ρπ(Rc⁴−rc⁴)Lc [kg·m²]."""
    return 0.5 * g.rho * math.pi * (g.Rc**4 - g.rc**4) * g.Lc


def mud_damping(g: Geometry, radius: float, length: float) -> float:
    """The Appendix's Cp(c) = 120·η·Rh²·R²/(Rh²−R²)·L [N·m·s/rad] (as printed)."""
    return 120.0 * g.eta * g.Rh**2 * radius**2 / (g.Rh**2 - radius**2) * length


def build_string(geometry: Geometry, elements: int = 40, wall_friction: float | None = None) -> StringModel:
    """The n-element lumped string of ``geometry`` (module docstring); ``wall_friction`` in N·m per m of pipe
    (None: the geometry's own);
    the geometry's ``sections`` below the drill pipe, top down, each in elements of about the pipe's element
    length (at least 2)."""
    if not (isinstance(elements, int) and elements >= 1):
        raise ParameterError(f"elements must be an integer >= 1, got {elements!r}")
    if wall_friction is None:
        wall_friction = geometry.wall_friction
    if not (math.isfinite(wall_friction) and wall_friction >= 0):
        raise ParameterError(f"wall_friction must be >= 0 N·m/m, got {wall_friction!r}")
    g = geometry
    pieces = [(g.Rp, g.rp, g.Lp, elements)]
    for sec in g.sections:
        pieces.append((sec.R, sec.r, sec.L, max(2, round(elements * sec.L / g.Lp))))
    # per node: inertia, damping, wall friction (each element gives half of its own to either end); per element k
    parts: list[list[np.ndarray]] = [[np.zeros(1)], [np.zeros(1)], [np.zeros(1)]]
    ks: list[np.ndarray] = []
    for R, r, L, n in pieces:
        polar, dx = math.pi * (R**4 - r**4) / 2.0, L / n
        for part, each in zip(parts, (g.rho * polar * dx, mud_damping(g, R, L) / n, wall_friction * dx), strict=True):
            part[-1][-1] += 0.5 * each
            part.append(np.full(n, each))
            part[-1][-1] = 0.5 * each
        ks.append(np.full(n, g.G * polar / dx))
    J, c, f = (np.concatenate(part) for part in parts)
    k = np.concatenate(ks)
    J[0] += g.Jm
    c[0] += g.Cm
    J[-1] += collar_inertia(g)
    c[-1] += mud_damping(g, g.Rc, g.Lc)
    f[0] = f[-1] = 0.0
    return StringModel(g, J, k, c, f)


def first_period(geometry: Geometry) -> float:
    """The first natural period [s] of the pipe held at the top, the collars at its end (``analytic_frequencies``)."""
    return 2.0 * math.pi / float(analytic_frequencies(geometry, 1)[0])


def analytic_frequencies(geometry: Geometry, count: int = 3) -> np.ndarray:
    """The lowest ``count`` natural frequencies [rad/s] of the continuous pipe held at the top with the
    collars' inertia at its end: the roots x = ωτ of x·tan(x) = Jp/Jc, one in each (mπ, mπ + π/2)."""
    from scipy.optimize import brentq  # here: scipy.optimize is 0.2 s of every tool's start, used by few

    ratio = pipe_inertia(geometry) / collar_inertia(geometry)
    roots = []
    for m in range(count):
        lo, hi = m * math.pi + 1e-12, m * math.pi + math.pi / 2 - 1e-12
        roots.append(brentq(lambda x: x * math.tan(x) - ratio, lo, hi))
    return np.array(roots) / travel_time(geometry)
