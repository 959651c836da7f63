"""Bit-rock interaction: cutting torque plus Karnopp dry friction (paper eq. 7-10).

Convention (the paper is silent on it): the external torque on the bit is
Te = k·ϕ − Cb·Ωb. Inside the stick band |Ωb| < Dv the bit holds while
|Te| <= Tc + Ts (then Tob = Te) and breaks away at Tc + Ts (Tob = (Tc + Ts)·sign(Te));
outside the band Tob = (Tc + Td)·sign(Ωb). The cutting torque Tc acts against the
motion like the friction does, and is part of the breakaway threshold.

All torques in N·m, speeds in rad/s, WOB in kg.
"""

from __future__ import annotations

import numpy as np

from drillstring_sim.core.params import DrillStringParams, Wob


def slip_torque(params: DrillStringParams, wob_kg: Wob) -> Wob:
    """|Tob| while the bit slides: Tc + Td [N·m]."""
    return params.cutting_torque + params.dynamic_friction_torque(wob_kg)


def breakaway_torque(params: DrillStringParams, wob_kg: Wob) -> Wob:
    """|Te| that frees a stuck bit: Tc + Ts [N·m]."""
    return params.cutting_torque + params.static_friction_torque(wob_kg)


def karnopp_torque(
    params: DrillStringParams,
    omega_b: float | np.ndarray,
    external_torque: float | np.ndarray,
    wob_kg: Wob,
) -> np.ndarray:
    """Torque-on-bit of the Karnopp model as a static function (eq. 9).

    Used by fixed-step integrators (the benchmark peers) and to tell what the
    friction is at a given state; the hybrid integrator handles sticking exactly.
    """
    omega_b = np.asarray(omega_b, dtype=float)
    te = np.asarray(external_torque, dtype=float)
    hold = breakaway_torque(params, wob_kg)
    slide = slip_torque(params, wob_kg)
    in_band = np.abs(omega_b) < params.Dv
    stuck = np.where(np.abs(te) <= hold, te, hold * np.sign(te))
    return np.where(in_band, stuck, slide * np.sign(omega_b))
