"""Physical parameters of the drill string, the drive and the bit-rock interaction.

Every value is SI: kg·m² for inertias, N·m·s/rad for viscous damping, N·m/rad for
stiffness, Ω, H, N·m/A, J/m³ (Pa) for the specific energy, m per revolution for the
depth of cut, m for radii, m/s² for gravity, rad/s for the Karnopp band.

Defaults are Tables 1 and 2 of the paper (Jt 999.35 kg·m², Jb 127.27 kg·m², ...).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, TypeVar

from drillstring_sim.errors import ParameterError

if TYPE_CHECKING:  # for the annotations only: this module computes with floats and loads no numpy
    import numpy as np

# a WOB [kg] and the torque computed from it: one value, or one per sample (the same type in and out)
Wob = TypeVar("Wob", float, "np.ndarray")

STEEL_DENSITY = 7850.0  # kg/m³
STEEL_SHEAR_MODULUS = 79.3e9  # Pa


@dataclass(frozen=True)
class DrillStringParams:
    """Parameters of equation (11) and of the bit-rock interaction (eq. 7-10).

    Attributes (SI units):
        Jt: equivalent inertia at the top of the string, drive included [kg·m²].
        Jb: equivalent inertia of the bottom-hole assembly [kg·m²].
        Ct: viscous damping at the top [N·m·s/rad].
        Cb: viscous damping at the bottom [N·m·s/rad].
        k: torsional stiffness of the drill pipe [N·m/rad].
        r: armature resistance [Ω].
        l: armature inductance [H].
        Km: motor constant [N·m/A] (= back-emf constant in V·s/rad).
        n: gearbox ratio [-]; the model uses K = n·Km for torque and back-emf.
        epsilon: intrinsic specific energy of the rock [J/m³].
        depth_of_cut: depth of cut per revolution [m/rev].
        mu_s, mu_d: static and dynamic dry-friction coefficients [-], mu_d <= mu_s.
        Rbit: bit radius [m].
        g: gravity [m/s²].
        Dv: Karnopp zero-velocity band [rad/s].
    """

    Jt: float = 999.35
    Jb: float = 127.27
    Ct: float = 51.38
    Cb: float = 39.79
    k: float = 481.29
    r: float = 0.01
    l: float = 0.005  # noqa: E741 - the paper's name for the inductance
    Km: float = 6.0
    n: float = 7.2
    epsilon: float = 130e6
    depth_of_cut: float = 0.004
    mu_s: float = 0.6
    mu_d: float = 0.4
    Rbit: float = 0.10
    g: float = 9.81
    Dv: float = 1e-3

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ParameterError(f"{f.name} must be a number, got {value!r}")
            if not math.isfinite(value):
                raise ParameterError(f"{f.name} must be finite, got {value!r}")
            object.__setattr__(self, f.name, float(value))
        for name in ("Jt", "Jb", "k", "r", "l", "Km", "n", "Rbit", "g", "Dv"):
            if getattr(self, name) <= 0.0:
                raise ParameterError(f"{name} must be > 0, got {getattr(self, name)!r}")
        for name in ("Ct", "Cb", "epsilon", "depth_of_cut", "mu_s", "mu_d"):
            if getattr(self, name) < 0.0:
                raise ParameterError(f"{name} must be >= 0, got {getattr(self, name)!r}")
        if self.mu_d > self.mu_s:
            raise ParameterError(f"mu_d must be <= mu_s, got mu_d={self.mu_d!r} > mu_s={self.mu_s!r}")

    @property
    def K(self) -> float:
        """Motor constant seen by the string, K = n·Km [N·m/A]."""
        return self.n * self.Km

    @property
    def cutting_torque(self) -> float:
        """Cutting torque Tc = ½·Rbit²·ε·d (eq. 8) [N·m]."""
        return 0.5 * self.Rbit**2 * self.epsilon * self.depth_of_cut

    def static_friction_torque(self, wob_kg: Wob) -> Wob:
        """Ts = ½·WOB·g·μs·Rbit (eq. 10) [N·m], WOB in kg."""
        return 0.5 * wob_kg * self.g * self.mu_s * self.Rbit

    def dynamic_friction_torque(self, wob_kg: Wob) -> Wob:
        """Td = ½·WOB·g·μd·Rbit (eq. 10) [N·m], WOB in kg."""
        return 0.5 * wob_kg * self.g * self.mu_d * self.Rbit

    def replace(self, **changes: float) -> DrillStringParams:
        """A copy with some fields changed (validated again)."""
        unknown = set(changes) - set(field_names())
        if unknown:
            raise ParameterError(f"unknown parameter {sorted(unknown)[0]!r}")
        return dataclasses.replace(self, **changes)

    def as_dict(self) -> dict[str, float]:
        return dataclasses.asdict(self)


PARAM_UNITS: dict[str, tuple[str, str]] = {  # field: (unit, meaning), for files and their documentation
    "Jt": ("kg·m²", "equivalent inertia at the top of the string, drive included"),
    "Jb": ("kg·m²", "equivalent inertia of the bottom-hole assembly"),
    "Ct": ("N·m·s/rad", "viscous damping at the top"),
    "Cb": ("N·m·s/rad", "viscous damping at the bottom"),
    "k": ("N·m/rad", "torsional stiffness of the drill pipe"),
    "r": ("Ω", "armature resistance"),
    "l": ("H", "armature inductance"),
    "Km": ("N·m/A", "motor constant (= back-emf constant in V·s/rad)"),
    "n": ("", "gearbox ratio; the model uses K = n·Km"),
    "epsilon": ("J/m³", "intrinsic specific energy of the rock"),
    "depth_of_cut": ("m/rev", "depth of cut per revolution"),
    "mu_s": ("", "static dry-friction coefficient"),
    "mu_d": ("", "dynamic dry-friction coefficient (<= mu_s)"),
    "Rbit": ("m", "bit radius"),
    "g": ("m/s²", "gravity"),
    "Dv": ("rad/s", "Karnopp zero-velocity band"),
}


def field_names() -> tuple[str, ...]:
    return tuple(f.name for f in dataclasses.fields(DrillStringParams))


@dataclass(frozen=True)
class Section:
    """A length of tubular between the drill pipe and the collars (heavy-weight pipe, a tapered string): outer and
    inner radius R, r [m] and length L [m], of the geometry's steel and in its hole."""

    R: float
    r: float
    L: float

    def __post_init__(self) -> None:
        if not (0 <= self.r < self.R and self.L > 0):
            raise ParameterError(f"a section needs 0 <= r < R and L > 0, got {self!r}")


@dataclass(frozen=True)
class Geometry:
    """Drill-string geometry for the Appendix formulas (SI units).

    Pipe (p) and collar (c) outer/inner radii R/r [m] and lengths L [m]; borehole
    radius Rh [m]; mud dynamic viscosity eta [Pa·s]; motor (and gearbox) inertia Jm
    [kg·m²] and damping Cm [N·m·s/rad] seen at the string; steel density rho [kg/m³]
    and shear modulus G [Pa]; ``sections``: tubulars between the pipe and the collars, top down;
    ``wall_friction`` [N·m per m of pipe]: a Coulomb friction of the string on the borehole wall (a deviated
    well's; the off-bottom rotating torque less the drive's, over the pipe's length), 0 in a vertical hole.
    """

    Rp: float
    rp: float
    Lp: float
    Rc: float
    rc: float
    Lc: float
    Rh: float
    eta: float
    Jm: float = 0.0
    Cm: float = 0.0
    rho: float = STEEL_DENSITY
    G: float = STEEL_SHEAR_MODULUS
    sections: tuple[Section, ...] = ()
    wall_friction: float = 0.0

    def __post_init__(self) -> None:
        for name in ("Rp", "Lp", "Rc", "Lc", "Rh", "rho", "G"):
            if not getattr(self, name) > 0:
                raise ParameterError(f"{name} must be > 0, got {getattr(self, name)!r}")
        for name in ("rp", "rc", "eta", "Jm", "Cm", "wall_friction"):
            if not getattr(self, name) >= 0:
                raise ParameterError(f"{name} must be >= 0, got {getattr(self, name)!r}")
        if self.rp >= self.Rp:
            raise ParameterError(f"rp must be < Rp, got rp={self.rp!r} >= Rp={self.Rp!r}")
        if self.rc >= self.Rc:
            raise ParameterError(f"rc must be < Rc, got rc={self.rc!r} >= Rc={self.Rc!r}")
        if self.Rh <= max(self.Rp, self.Rc, *(sec.R for sec in self.sections)):
            raise ParameterError(f"Rh must exceed the pipe, section and collar radii, got Rh={self.Rh!r}")


def from_geometry(geometry: Geometry, **overrides: float) -> DrillStringParams:
    """Model parameters from a drill-string geometry (paper Appendix).

    Jp = ½ρπ(Rp⁴−rp⁴)Lp, Jc = ½ρπ(Rc⁴−rc⁴)Lc, k = G·I/Lp with I = π(Rp⁴−rp⁴)/2,
    Cp(c) = 120·η·Rh²·Rp(c)²/(Rh²−Rp(c)²)·Lp(c) (the Appendix formula as printed),
    Jt = Jm + Jp/3, Jb = Jc + Jp/3, Ct = Cm + Cp/2, Cb = Cc + Cp/2.
    With ``sections`` (where the paper is silent) each is pipe in series: their inertia and damping join Jp and
    Cp, their compliance L/(G·I) the pipe's (k = 1 / Σ L/(G·I)).
    The electrical and bit-rock fields keep Table 1-2 values unless overridden.
    """
    g = geometry
    tubes = ((g.Rp, g.rp, g.Lp), *((sec.R, sec.r, sec.L) for sec in g.sections))
    jp = sum(0.5 * g.rho * math.pi * (R**4 - r**4) * L for R, r, L in tubes)
    jc = 0.5 * g.rho * math.pi * (g.Rc**4 - g.rc**4) * g.Lc
    k = 1.0 / sum(L / (g.G * math.pi * (R**4 - r**4) / 2.0) for R, r, L in tubes)
    cp = sum(120.0 * g.eta * g.Rh**2 * R**2 / (g.Rh**2 - R**2) * L for R, r, L in tubes)
    cc = 120.0 * g.eta * g.Rh**2 * g.Rc**2 / (g.Rh**2 - g.Rc**2) * g.Lc
    values = dict(
        Jt=g.Jm + jp / 3.0,
        Jb=jc + jp / 3.0,
        Ct=g.Cm + cp / 2.0,
        Cb=cc + cp / 2.0,
        k=k,
    )
    values.update(overrides)
    return DrillStringParams(**values)
