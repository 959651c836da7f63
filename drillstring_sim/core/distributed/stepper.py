"""Fixed-step integration of the lumped string with set-valued friction (Moreau's time-stepping).

Each step of length h is symplectic Euler with the viscous damping, the drive and the friction implicit:

    J·(ω⁺ − ω) = h·(F(θ) − c·ω⁺ + T_drive⁺) + P_friction,   θ⁺ = θ + h·ω⁺

F the spring torques of the elements on each node. The friction impulse P is the one of Coulomb's law at
the new speed: a node whose friction-free momentum J·ω + h·F is within h·T_hold of zero stops exactly
(ω⁺ = 0), otherwise it slides with P = −h·T_slide·sign. At the bit this is the paper's law (eq. 7-10):
a stuck bit holds while |F| ≤ Tc + Ts and breaks away beyond; a sliding bit feels Tc + Td against its
motion and stops within the step in which its speed would cross zero, if the hold can take it. No Karnopp
band is needed: stick entries and breakaways are resolved to the step h (1 ms or less), and the torque on a
stuck bit is the spring torque holding it. The wall friction along the pipe is the same law with one
coefficient (hold = slide).

Where the paper is silent: ``stribeck`` > 0 [rad/s] spreads the bit's drop from hold to slide over the
speed, Tslide(Ω) = Tc + Td + (Ts − Td)·exp(−|Ω|/stribeck) (a Stribeck-type velocity weakening, which is
what lets a higher mode take the stick-slip over); 0 is the paper's law, the drop at zero speed.
``wall_weakening`` (excess, speed) does the same for the wall friction along the pipe: hold f·(1 + excess), slide
f·(1 + excess·exp(−|Ω|/speed)); (0, ·) is Coulomb's, hold = slide.

Stable for h below the travel time of one element Δx/c (the chain's highest frequency is 2c/Δx);
``max_step`` keeps h ≤ ½·Δx/c and ≤ 1 ms. The DC motor's (Ω0, i) pair and the PI speed controller's
(Ω0, ∫e) pair are solved together, implicitly, so a stiff drive does not limit h.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from drillstring_sim.core.bit_rock import breakaway_torque, slip_torque
from drillstring_sim.core.distributed.drive import DcMotor, SpeedControl
from drillstring_sim.core.distributed.string import StringModel
from drillstring_sim.core.params import DrillStringParams


def max_step(model: StringModel, limit: float = 1e-3) -> float:
    """The largest step [s] used for ``model``: ½ of an element's travel time, and ``limit``."""
    g = model.geometry
    return min(limit, 0.5 * (g.Lp / model.elements) / math.sqrt(g.G / g.rho))


@dataclass
class EnergyFlows:
    """Energy since the start [J]: the drive's work on the string, and what the viscous damping and the friction
    (bit and wall) took."""

    work_in: float = 0.0
    viscous: float = 0.0
    friction: float = 0.0


class StringStepper:
    """The string's state and one step of it. ``theta``, ``omega`` (n+1,) node angles [rad] and speeds
    [rad/s], ``current`` [A] (DC motor), ``integral`` [rad] (PI), ``stuck`` the bit's state; after a step
    ``drive_torque`` [N·m] (at the string), ``tob`` [N·m]; ``flows`` the ``EnergyFlows`` since the start."""

    def __init__(
        self,
        model: StringModel,
        params: DrillStringParams,
        drive: DcMotor | SpeedControl,
        h: float,
        stribeck: float = 0.0,
        wall_weakening: tuple[float, float] = (0.0, 1.0),
    ) -> None:
        self.model, self.params, self.drive, self.h = model, params, drive, float(h)
        self.stribeck = float(stribeck)
        self.wall_weakening = (float(wall_weakening[0]), float(wall_weakening[1]))
        n = model.elements
        self.theta = np.zeros(n + 1)
        self.omega = np.zeros(n + 1)
        self.current = self.integral = 0.0
        self.stuck = True
        self.drive_torque = self.tob = 0.0
        self.flows = EnergyFlows()
        self._a = model.J + self.h * model.c

    def spring_torques(self) -> np.ndarray:
        """The torque carried down each element k·(θj − θj+1) [N·m], (n,)."""
        return self.model.k * (self.theta[:-1] - self.theta[1:])

    def step(self, command: float, wob_kg: float) -> None:
        """One step with the drive's command (volts, or the speed setpoint in rad/s) and the WOB [kg]."""
        m, h = self.model, self.h
        ts = self.spring_torques()
        F = np.empty(ts.size + 1)
        F[0] = -ts[0]
        F[1:-1] = ts[:-1] - ts[1:]
        F[-1] = ts[-1]
        p = m.J * self.omega + h * F
        w = self._wall(p)
        w[0] = self._top(float(p[0]), command)
        w[-1] = self._bit(float(p[-1]), float(F[-1]), wob_kg)
        e = self.flows
        e.work_in += h * self.drive_torque * w[0]
        e.viscous += h * float(np.dot(m.c, w * w))
        e.friction += float(np.dot(p[1:-1] - self._a[1:-1] * w[1:-1], w[1:-1])) + h * self.tob * w[-1]
        self.omega = w
        self.theta += h * w

    def _wall(self, p: np.ndarray) -> np.ndarray:
        """The nodes' new speeds under the wall friction (Moreau, vectorised): a node at rest holds while |p| ≤ h·hold,
        a moving one feels h·slide against its motion and stops in the step its speed would cross zero."""
        h, a, om = self.h, self._a, self.omega
        excess, speed = self.wall_weakening
        hold = h * self.model.f * (1.0 + excess)
        slide = h * self.model.f * (1.0 + excess * np.exp(-np.abs(om) / speed)) if excess > 0 else hold
        moving = om != 0.0
        sign = np.where(moving, np.sign(om), np.sign(p))
        w = (p - slide * sign) / a
        cross = moving & (w * sign <= 0.0)
        held = (~moving | cross) & (np.abs(p) <= hold)
        w = np.where(cross, (p - slide * np.sign(p)) / a, w)
        return np.where(held, 0.0, w)

    def _top(self, p0: float, command: float) -> float:
        h, a0 = self.h, float(self._a[0])
        if isinstance(self.drive, DcMotor):
            par = self.params
            K, li = par.K, par.l * self.current + h * command
            det = a0 * (par.l + h * par.r) + (h * K) ** 2
            w0 = (p0 * (par.l + h * par.r) + h * K * li) / det
            self.current = (a0 * li - h * K * p0) / det
            self.drive_torque = K * self.current
            return w0
        kp, ki = self.drive.kp, self.drive.ki
        w0 = (p0 + h * kp * command + h * ki * (self.integral + h * command)) / (a0 + h * kp + h * h * ki)
        self.integral += h * (command - w0)
        self.drive_torque = kp * (command - w0) + ki * self.integral
        self.current = self.drive_torque / self.params.K
        return w0

    def _bit(self, pb: float, spring: float, wob_kg: float) -> float:
        h, ab = self.h, float(self._a[-1])
        slide = float(slip_torque(self.params, wob_kg))
        hold = float(breakaway_torque(self.params, wob_kg))
        if self.stribeck > 0:  # the drop from hold to slide spread over speeds ~ stribeck (at the last speed)
            slide += (hold - slide) * math.exp(-abs(self.omega[-1]) / self.stribeck)
        if self.stuck:
            if abs(pb) <= h * hold:
                self.tob = spring
                return 0.0
            s = math.copysign(1.0, pb)
        else:
            s = math.copysign(1.0, self.omega[-1])
            w = (pb - h * slide * s) / ab
            if w * s > 0:
                self.tob = slide * s
                return w
            if abs(pb) <= h * hold:
                self.stuck = True
                self.tob = spring
                return 0.0
            s = math.copysign(1.0, pb)
        self.stuck = False
        self.tob = slide * s
        return (pb - h * slide * s) / ab

    def energy(self) -> float:
        """Kinetic plus strain energy now [J]."""
        ts = self.spring_torques()
        return 0.5 * float(np.dot(self.model.J, self.omega**2)) + 0.5 * float(np.dot(ts, ts / self.model.k))
