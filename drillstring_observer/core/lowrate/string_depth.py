"""The string at a bit depth: its stiffness, BHA inertia, first-mode period, travel time and impedance from the
geometry the params file describes, with the pipe as long as the depth asks (issue 25).

A well deepens: the pipe grows by a stand at a time, so k = G·I/L falls and the period and travel time grow.
The collars (and any tubulars between them and the pipe, ``Geometry.sections``) stay as they are; the pipe
is the rest of the bit's measured depth. The relation from the surface torque swing to the bit's speed swing
(``gain``) is the first torsional mode's: for a pipe held at the top with the collars at its end the mode shape
is sin(βx), so the bit's speed amplitude is the top torque's × sin(ωτ)/Z (Z = I·√(G·ρ), τ = L/c); a long
pipe without collars (ωτ = π/2) gives ΔT/Z (Kyllingstad & Nessjøen, SPE 119660), a short stiff one (ωτ small)
gives ΔT·ω/k = ΔT/√(k·Jb), the two-inertia model's.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from functools import lru_cache

from drillstring_sim.core.distributed.string import analytic_frequencies, impedance, travel_time
from drillstring_sim.core.params import Geometry, from_geometry

MIN_PIPE = 10.0  # m: a bit shallower than the BHA plus this is given this much pipe (the figures say so)
DEPTH_STEP = 1.0  # m: depths are rounded to this for the cache (a period changes by < 0.1 % per metre)


@dataclass(frozen=True)
class StringAt:
    """The string with its bit at ``depth_m`` (None: the geometry as the params file gives it)."""

    depth_m: float | None
    pipe_length_m: float
    stiffness: float  # N·m/rad, lumped k = G·I/L (Appendix)
    bha_inertia: float  # kg·m², lumped Jb = Jc + Jp/3 (Appendix)
    period_s: float  # the first torsional mode's, the top held
    travel_time_s: float  # τ = L/c down the pipe
    impedance: float  # N·m·s/rad, Z of the pipe at the top
    gain: float  # rad/s of the bit's speed swing per N·m of the top torque's: sin(ωτ)/Z
    clipped: bool = False  # the depth was shallower than the BHA + MIN_PIPE


def bha_length(g: Geometry) -> float:
    """The collars and the tubulars between them and the pipe [m]: the bit's depth minus the pipe's."""
    return g.Lc + sum(s.L for s in g.sections)


def string_at(geometry: Geometry, depth: float | None = None) -> StringAt:
    """The string with the bit at ``depth`` m measured depth (None or NaN: the geometry's own pipe length)."""
    if depth is None or not math.isfinite(depth):
        return _string(geometry, None)
    return _string(geometry, round(depth / DEPTH_STEP) * DEPTH_STEP)


@lru_cache(maxsize=4096)
def _string(g: Geometry, depth: float | None) -> StringAt:
    clipped = False
    if depth is not None:
        pipe = depth - bha_length(g)
        clipped = pipe < MIN_PIPE
        g = dataclasses.replace(g, Lp=max(pipe, MIN_PIPE))
    lumped = from_geometry(g)
    omega = float(analytic_frequencies(g, 1)[0])
    tau, z = travel_time(g), impedance(g)
    return StringAt(
        depth_m=depth,
        pipe_length_m=g.Lp,
        stiffness=lumped.k,
        bha_inertia=lumped.Jb,
        period_s=2.0 * math.pi / omega,
        travel_time_s=tau,
        impedance=z,
        gain=math.sin(omega * tau) / z,
        clipped=clipped,
    )
