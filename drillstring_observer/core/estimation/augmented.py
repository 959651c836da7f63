"""The augmented model of the PI unknown-input observer (paper eq. 13) and its pole sets.

The augmented system Z = (X, d), d = Tob:

    Ż = Az·Z + Bz·u,   Y = Cz·Z,   Az = [[A, E], [0, 0]], Bz = [B; 0], Cz = [C, 0]

with the typical magnitude of each state and output, so that designs can work in scaled
(well conditioned) coordinates.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum

import numpy as np

from drillstring_observer.errors import ObserverDesignError
from drillstring_sim.core.model import linear_model, mechanical_model
from drillstring_sim.core.params import DrillStringParams

POLE_PRESETS = {
    "paper": (-10.0, -50.0, -70.0, -100.0, -130.0),
    "paper-perturbed": (-10.0, -100.0, -110.0, -120.0, -130.0),
}


class Variant(str, Enum):
    CURRENT = "current"  # states (ϕ, Ωt, Ωb, i, Tob), input v, outputs (Ωt, i)
    TORQUE = "torque"  # states (ϕ, Ωt, Ωb, Tob), input surface torque, output Ωt


@dataclass(frozen=True)
class AugmentedSystem:
    """Continuous augmented model with its scaling (SI units)."""

    Az: np.ndarray
    Bz: np.ndarray
    Cz: np.ndarray
    state_names: tuple[str, ...]
    output_names: tuple[str, ...]
    input_name: str
    state_scale: np.ndarray  # typical magnitude of each state
    output_scale: np.ndarray

    @property
    def n(self) -> int:
        return self.Az.shape[0]

    @property
    def ny(self) -> int:
        return self.Cz.shape[0]


SPEED_SCALE = 3.0  # rad/s: the typical speed of every rig (the parameters carry no nominal speed)


def rig_scales(params: DrillStringParams) -> dict[str, float]:
    """The rig's typical magnitudes (SI): torque T = max(Tc, k·1 rad, 1 N·m) [N·m], the motor
    current that gives it, T/K [A], and speed [rad/s]; they scale the states of the design and
    the Kalman tuning's defaults (``gains.rig_tuning``)."""
    torque = max(params.cutting_torque, params.k, 1.0)
    return {"torque": torque, "current": torque / params.K, "speed": SPEED_SCALE}


def augmented_system(params: DrillStringParams, variant: Variant | str = Variant.CURRENT) -> AugmentedSystem:
    """Az, Bz, Cz of eq. (13) from the model's own matrices, checked observable."""
    variant = Variant(variant)
    lm = linear_model(params) if variant is Variant.CURRENT else mechanical_model(params)
    n = lm.A.shape[0]
    Az = np.zeros((n + 1, n + 1))
    Az[:n, :n] = lm.A
    Az[:n, n:] = lm.E
    Bz = np.vstack([lm.B, [[0.0]]])
    Cz = np.hstack([lm.C, np.zeros((lm.C.shape[0], 1))])
    rig = rig_scales(params)
    torque, speed = rig["torque"], rig["speed"]
    scales = {"twist": torque / params.k, "top_speed": speed, "bit_speed": speed, "current": rig["current"]}
    sx = np.array([scales[s] for s in lm.state_names] + [torque])
    sy = np.array([scales[s] for s in lm.output_names])
    system = AugmentedSystem(Az, Bz, Cz, (*lm.state_names, "torque_on_bit"), lm.output_names, lm.input_name, sx, sy)
    check_observable(system)
    return system


def check_observable(system: AugmentedSystem) -> None:
    """Refuse an unobservable (Az, Cz) with a clear error.

    Popov-Belevitch-Hautus test on the scaled system: for every eigenvalue λ of Az the
    stacked [Az − λI; Cz] has full column rank. Unlike the rank of the observability matrix
    (powers of Az up to n−1), it does not depend on how far apart the system's time scales
    are: a lab rig's 500 rad/s electrical pole beside its 16 rad/s torsional mode spans ten
    orders of magnitude in Az⁴ and read as rank-deficient.
    """
    S, Sy = np.diag(system.state_scale), np.diag(1.0 / system.output_scale)
    A = np.linalg.solve(S, system.Az @ S)
    C = Sy @ system.Cz @ S
    n = system.n
    scale = max(np.linalg.norm(A, 2), np.linalg.norm(C, 2))
    for lam in np.linalg.eigvals(A):
        sv = np.linalg.svd(np.vstack([A - lam * np.eye(n), C]), compute_uv=False)
        if sv[-1] <= 1e-9 * max(scale, abs(lam)):
            raise ObserverDesignError(
                f"(Az, Cz) is not observable from {', '.join(system.output_names)} "
                f"(the mode at {lam:.4g} rad/s does not reach the outputs); check the parameters"
            )


def parse_poles(spec: str | tuple[float, ...] | list[float], n: int) -> tuple[float, ...]:
    """A preset name or a comma list of real negative poles (rad/s); n poles needed.

    For the torque variant (4 states) a 5-pole preset drops its fastest pole.
    """
    if isinstance(spec, str):
        if spec in POLE_PRESETS:
            poles = POLE_PRESETS[spec][:n]
        else:
            try:
                poles = tuple(float(p) for p in spec.split(",") if p.strip())
            except ValueError:
                raise ObserverDesignError(
                    f"poles must be {' or '.join(POLE_PRESETS)} or a comma list of numbers, got {spec!r}"
                ) from None
    else:
        poles = tuple(float(p) for p in spec)
    if len(poles) != n:
        raise ObserverDesignError(f"need {n} poles for this observer, got {len(poles)}: {poles}")
    for p in poles:
        if not (math.isfinite(p) and p < 0):
            raise ObserverDesignError(f"poles must be finite and negative (stable), got {p!r}")
    if len(set(poles)) != len(poles):
        raise ObserverDesignError(f"poles must be distinct, got {poles}")
    return poles
