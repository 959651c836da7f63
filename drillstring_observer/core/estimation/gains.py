"""The observer gain designs, registered by name: ``DESIGNS[name]`` is the one place a
design is defined (what it needs, its label, its discrete recursion for a period).

* ``kalman`` — the steady-state Kalman filter of the exactly discretised augmented model
  (Tob a random walk) for the actual sample period, with the measurement noise variances
  as parameters. This is the design for real, noisy sensors.
* ``poles`` — the paper's continuous PIO gain Kz = (KP; KI) by pole placement, computed in
  scaled coordinates (states and outputs divided by their typical magnitudes) so that
  ``place_poles`` is well conditioned; run on samples with the mapped poles e^{p·dt}.

A new design is one class here: subclass ``GainDesign``, set ``name``, decorate with
``@register``; ``design_observer``, the command-line ``--design`` choices and the node's
parameter description read ``DESIGNS``.
"""

from __future__ import annotations

import math
import threading
import warnings
from dataclasses import dataclass
from typing import ClassVar, Protocol, cast

import numpy as np
from scipy.linalg import solve_discrete_are

from drillstring_observer.core.estimation.augmented import AugmentedSystem, rig_scales
from drillstring_observer.core.estimation.discretise import DiscreteObserver, filter_form, scaled_discrete, van_loan
from drillstring_observer.errors import ObserverDesignError
from drillstring_sim.core.params import DrillStringParams


class ObserverDesign(Protocol):
    """What a gain design reads of the design it serves (``design.ObserverDesign`` is the one there is)."""

    system: AugmentedSystem
    poles: tuple[float, ...]
    Kz: np.ndarray | None
    tuning: KalmanTuning


class GainDesign:
    """One gain design: what it takes, its continuous data, its recursion for a period."""

    name: ClassVar[str]
    uses_poles: ClassVar[bool] = False  # the `poles` argument is parsed and kept
    uses_tuning: ClassVar[bool] = False  # the KalmanTuning is part of the design

    def continuous_gain(self, system: AugmentedSystem, poles: tuple[float, ...] | None) -> np.ndarray | None:
        """Design-time data kept on the design (the continuous gain), or None."""
        return None

    def label(self, design: ObserverDesign) -> str:
        return self.name

    def discretise(self, design: ObserverDesign, dt: float) -> DiscreteObserver:
        """The recursion for period ``dt`` (s)."""
        raise NotImplementedError


DESIGNS: dict[str, GainDesign] = {}


def register(cls: type[GainDesign]) -> type[GainDesign]:
    """Class decorator: make a design selectable by its ``name``."""
    DESIGNS[cls.name] = cls()
    return cls


def design_names() -> tuple[str, ...]:
    """The registered design names, in registration order."""
    return tuple(DESIGNS)


def design_spec(name: str) -> GainDesign:
    """The design registered as ``name``; an ObserverDesignError naming the choices if none."""
    spec = DESIGNS.get(getattr(name, "value", name)) if isinstance(name, str) else None
    if spec is None:
        raise ObserverDesignError(f"design must be {' or '.join(map(repr, DESIGNS))}, got {name!r}")
    return spec


# The defaults on Table 1's rig (tuned on voltage-step, σ(Ωt) 0.01 rad/s, σ(i) 0.1 A), and
# the power of each rig scale (torque, current, speed) that carries them to another rig.
TABLE1_TUNING = {
    "speed_std": 0.03,
    "current_std": 0.3,
    "torque_std": 15.0,
    "tob_walk": 1e7,
    "bit_accel": 1.0,
    "top_accel": 1e-7,
}
TUNING_SCALING = {
    "speed_std": ("speed", 0),
    "current_std": ("current", 0),
    "torque_std": ("torque", 1),
    "tob_walk": ("torque", 2),
    "bit_accel": ("speed", 2),
    "top_accel": ("speed", 2),
}


@dataclass(frozen=True)
class KalmanTuning:
    """Noise model of the Kalman design (SI units); a field left None is derived from the rig.

    Measurement std used by the design: surface speed [rad/s], motor current [A],
    surface torque [N·m]. Set them to about 3× the sensors' white-noise std: Tob is
    not really a random walk (it ramps while stuck and jumps at breakaway), and the
    extra measurement weight absorbs that model error. Process: Tob random-walk
    intensity [(N·m)²/s], bit and top-drive acceleration noise [(rad/s)²/s].

    Defaults (``for_rig``): ``TABLE1_TUNING`` (tuned on ``voltage-step`` with σ(Ωt) =
    0.01 rad/s and σ(i) = 0.1 A; README, "Observer accuracy") times the rig's scales
    relative to Table 1's (``augmented.rig_scales``, powers in ``TUNING_SCALING``): the torque
    scale T = max(Tc, k·1 rad, 1 N·m) gives ``torque_std`` × T/T₁ and ``tob_walk`` × (T/T₁)²;
    the acceleration noises go with the speed scale squared (3 rad/s on every rig: the
    parameters carry no nominal speed). ``speed_std`` and ``current_std`` are the sensors'
    (≈ 3× their noise), not the rig's: scaled with the current scale T/K the lab rig's
    current_std (0.02 A) falls below a 0.1 A sensor's noise and its RTS error triples
    (0.94 against 0.27 rad/s at 100 Hz; README, "The observer"). On Table 1's parameters the
    ratios are exactly 1, so the values are exactly ``TABLE1_TUNING``'s.
    """

    speed_std: float | None = None
    current_std: float | None = None
    torque_std: float | None = None
    tob_walk: float | None = None
    bit_accel: float | None = None
    top_accel: float | None = None

    def __post_init__(self) -> None:
        for name, value in self.__dict__.items():
            if value is None:
                continue
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ObserverDesignError(f"kalman {name} must be > 0, got {value!r}")

    def for_rig(self, params: DrillStringParams) -> KalmanTuning:
        """This tuning with every field left None set to the rig's default (``rig_tuning``)."""
        rig = rig_tuning(params)
        return KalmanTuning(**{k: (rig[k] if v is None else v) for k, v in self.__dict__.items()})


def rig_tuning(params: DrillStringParams) -> dict[str, float]:
    """The default tuning for ``params``: ``TABLE1_TUNING`` × the rig's scales over Table 1's."""
    mine, ref = rig_scales(params), rig_scales(DrillStringParams())
    out = {}
    for name, (scale, power) in TUNING_SCALING.items():
        ratio = mine[scale] / ref[scale]  # exactly 1.0 on Table 1
        out[name] = TABLE1_TUNING[name] * ratio**power
    return out


@register
class KalmanDesign(GainDesign):
    """Steady-state Kalman gain of the discretised model for each period."""

    name = "kalman"
    uses_tuning = True

    def discretise(self, design: ObserverDesign, dt: float) -> DiscreteObserver:
        Phi, Gam, L, _, _ = kalman_steady(design, dt)
        return filter_form(design.system, L, Phi, Gam, dt)


def kalman_model(
    design: ObserverDesign, dt: float
) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray], np.ndarray, np.ndarray]:
    """The discrete stochastic model of the Kalman design over ``dt`` (s): Φ (n × n),
    (Γ1, Γ2) (n × 1 each), Qd (n × n, Van Loan, plus the held surface-torque noise for the
    torque variant) and R (ny × ny), unscaled SI."""
    sys_ = design.system
    _, Phi, Gam, _, _ = scaled_discrete(sys_, dt)
    t = design.tuning
    qc = np.zeros(sys_.n)
    names = sys_.state_names
    qc[names.index("torque_on_bit")] = t.tob_walk
    qc[names.index("bit_speed")] = t.bit_accel
    qc[names.index("top_speed")] = t.top_accel
    Qd = van_loan(sys_.Az, np.diag(qc), dt)
    if sys_.input_name == "surface_torque":
        # the measured torque drives the model: its noise, held over the interval, is process noise
        Qd = Qd + (Gam[0] @ Gam[0].T) * cast(float, t.torque_std) ** 2
    speed_std = cast(float, t.speed_std)  # (the design's tuning is for_rig's: no field left None)
    if sys_.input_name == "surface_torque":
        # below 100 Hz the torque variant's samples cannot follow the drive mode a step
        # excites: that model error is measurement noise (×10 at 10 Hz; tuned on voltage-step)
        speed_std *= max(1.0, dt / TORQUE_RATE_REF)
    stds = {"top_speed": speed_std, "current": cast(float, t.current_std)}
    R = np.diag([stds[o] ** 2 for o in sys_.output_names])
    return Phi, Gam, Qd, R


TORQUE_RATE_REF = 0.01  # s: the torque variant's speed_std is the tuning's up to this period


def kalman_steady(design: ObserverDesign, dt: float):
    """(Φ, (Γ1, Γ2), L, Pp, Pf) of the steady-state Kalman filter over ``dt``: the gain L
    (n × ny) and the predicted and filtered covariances Pp, Pf (n × n, SI), from the DARE
    solved in scaled coordinates."""
    sys_ = design.system
    S, Phi, Gam, Phis, Cs = scaled_discrete(sys_, dt)
    _, _, Qd, R = kalman_model(design, dt)
    Si = np.diag(1.0 / sys_.state_scale)
    Rs = R / np.outer(sys_.output_scale, sys_.output_scale)
    Qs = Si @ Qd @ Si
    try:
        P = solve_discrete_are(Phis.T, Cs.T, Qs, Rs)
    except (ValueError, np.linalg.LinAlgError) as err:
        raise ObserverDesignError(f"Kalman design failed at dt={dt}: {err}") from None
    Ls = P @ Cs.T @ np.linalg.inv(Cs @ P @ Cs.T + Rs)
    L = S @ Ls / sys_.output_scale[None, :]
    Pfs = P - Ls @ Cs @ P
    Pfs = 0.5 * (Pfs + Pfs.T)
    return Phi, Gam, L, S @ P @ S, S @ Pfs @ S


def place_observer_poles(system: AugmentedSystem, poles: tuple[float, ...]) -> np.ndarray:
    """Continuous PIO gain Kz (n × ny) with eig(Az − Kz·Cz) = poles, designed scaled."""
    from scipy.signal import place_poles  # the poles design only: scipy.signal's import is 0.5 s of a start

    S = np.diag(system.state_scale)
    A = np.linalg.solve(S, system.Az @ S)
    C = (system.Cz @ S) / system.output_scale[:, None]
    with warnings.catch_warnings():
        # YT's robustness iterations often stop short ("convergence was not reached");
        # the placement itself is checked below, which is what matters.
        warnings.simplefilter("ignore", UserWarning)
        try:
            res = place_poles(A.T, C.T, np.array(poles), method="YT", maxiter=100)
        except (ValueError, np.linalg.LinAlgError) as err:
            raise ObserverDesignError(f"pole placement failed for {poles}: {err}") from None
    L = res.gain_matrix.T  # scaled gain
    Kz = S @ L / system.output_scale[None, :]
    placed = np.sort(np.linalg.eigvals(A - L @ C).real)
    want = np.sort(np.array(poles))
    if not np.all(np.abs(placed - want) <= 1e-6 * np.abs(want)):
        raise ObserverDesignError(f"pole placement inaccurate for {poles}: got {placed}")
    return Kz


_WARNINGS_LOCK = threading.Lock()


@register
class PolesDesign(GainDesign):
    """The paper's PIO by pole placement (eq. 15), run with the mapped poles."""

    name = "poles"
    uses_poles = True

    def continuous_gain(self, system: AugmentedSystem, poles: tuple[float, ...] | None) -> np.ndarray | None:
        return place_observer_poles(system, cast(tuple[float, ...], poles))  # (uses_poles: always given)

    def label(self, design: ObserverDesign) -> str:
        return "poles(" + ",".join(f"{p:g}" for p in design.poles) + ")"

    def discretise(self, design: ObserverDesign, dt: float) -> DiscreteObserver:
        """Discrete PIO with the error poles e^{p·dt} of the continuous design.

        The continuous gain Kz run on held samples does not converge (its gains are
        ~1e9 and amplify the hold error); placing the mapped poles on the exact
        discretisation gives the same error decay rates, exactly at the samples.
        """
        from scipy.signal import place_poles  # as in place_observer_poles

        S, Phi, Gam, Phis, Cs = scaled_discrete(design.system, dt)
        zp = np.exp(np.array(design.poles) * dt)
        with _WARNINGS_LOCK, warnings.catch_warnings():  # catch_warnings is process-wide: one thread at a time
            warnings.simplefilter("ignore", UserWarning)
            try:
                res = place_poles(Phis.T, (Cs @ Phis).T, zp, method="YT", maxiter=5)
            except (ValueError, np.linalg.LinAlgError) as err:
                raise ObserverDesignError(f"discrete pole placement failed at dt={dt}: {err}") from None
        L = S @ res.gain_matrix.T / design.system.output_scale[None, :]
        return filter_form(design.system, L, Phi, Gam, dt)
