"""Exact hybrid integration of equation (11) with Karnopp stick-slip.

Between switching events the model is linear with constant inputs in each of three
modes (stuck, sliding forward, sliding backward), so its solution is known in closed
form: ξ(τ) = ξeq + V·(e^{λτ} ∘ c) from the eigen-decomposition of the mode matrix.
The integrator therefore never takes a numerical step through a discontinuity:

* it scans the mode's switching functions on a grid of the internal step ``h``
  (grazing touches between grid points are caught from the derivative sign),
* locates the crossing to ~1e-12 s with Brent's method on the exact solution,
* switches mode and restarts the closed-form solution from the switching state.

The closed-form flow and the event search live in ``flow.py`` (with what makes them fast).

The internal step only sets the event-search resolution; results do not depend on it
(tested from 0.1 ms to 5 ms). Outputs are evaluated exactly at any requested times,
so the output rate is independent of the internal step.

An axial-vibration perturbation of the WOB, WOB(t) = W0 + Σ a·sin(2πf·t + φ), is
integrated exactly too: each harmonic is a pair of linear oscillator states.

Stick band (Karnopp band Dv): a sliding bit whose speed enters |Ωb| < Dv is treated as
stopped (Ωb := 0; the kinetic energy ½·Jb·Dv² that this removes is bit dissipation)
if |Te| <= Tc + Ts, otherwise it is driven through zero and slides the other way.
A stuck bit breaks away when |k·ϕ| reaches Tc + Ts (Te = k·ϕ since Ωb = 0).
"""

from __future__ import annotations

import math
from enum import IntEnum
from typing import NamedTuple

import numpy as np

from drillstring_sim.core.flow import Flow, first_event
from drillstring_sim.core.model import linear_model
from drillstring_sim.core.params import DrillStringParams
from drillstring_sim.core.samples import Harmonic, Samples

# layout of the full hybrid state ξ
PHI, WT, WB, CUR = 0, 1, 2, 3
N_BASE = 4


class Mode(IntEnum):
    STICK = 0
    SLIP_FORWARD = 1
    SLIP_BACKWARD = -1


class HybridSimulator:
    """Streaming exact simulator of equation (11) with Karnopp stick-slip.

    ``advance(t_stop, sample_times)`` integrates to ``t_stop`` and returns the states at
    the given times (seconds, increasing, within (t, t_stop]). The driller's inputs
    (voltage, WOB, parameters) may be changed between calls; they take effect at the
    current time.
    """

    def __init__(
        self,
        params: DrillStringParams,
        voltage: float,
        wob_kg: float,
        harmonics: tuple[Harmonic, ...] = (),
        step: float = 1e-3,
        t0: float = 0.0,
    ) -> None:
        if not (step > 0.0 and math.isfinite(step)):
            raise ValueError(f"step must be > 0, got {step!r}")
        self.step = float(step)
        self.harmonics = tuple(harmonics)
        self.t = float(t0)
        n = N_BASE + 2 * len(self.harmonics)
        self.xi = np.zeros(n)
        for j, h in enumerate(self.harmonics):
            ang = 2.0 * math.pi * h.frequency * self.t + h.phase
            self.xi[N_BASE + 2 * j] = math.sin(ang)
            self.xi[N_BASE + 2 * j + 1] = math.cos(ang)
        self.top_angle = 0.0
        self.mode = Mode.STICK
        self.armed = False
        self.events = 0
        self.dissipated_reset = 0.0  # J, kinetic energy removed by band resets
        self._flows: dict[tuple[Mode, bool], Flow] = {}
        self._act: dict[bool, np.ndarray] = {}
        self._eqs: dict[tuple, tuple[Flow, np.ndarray, np.ndarray, np.ndarray]] = {}
        self.params = params
        self.voltage = float(voltage)
        self.wob = float(wob_kg)
        self._check_wob()
        self._settle_stick()

    # ----------------------------------------------------------- inputs
    def set_voltage(self, voltage: float) -> None:
        self.voltage = float(voltage)

    def set_wob(self, wob_kg: float) -> None:
        self.wob = float(wob_kg)
        self._check_wob()
        self._settle_stick()

    def set_params(self, params: DrillStringParams) -> None:
        self.params = params
        self._flows.clear()
        self._settle_stick()

    def _check_wob(self) -> None:
        swing = sum(abs(h.amplitude) for h in self.harmonics)
        if not (self.wob >= swing and math.isfinite(self.wob)):
            raise ValueError(f"weight on bit must be >= its perturbation amplitude {swing}, got {self.wob!r}")

    # ----------------------------------------------------------- model pieces
    def _wob_terms(self) -> np.ndarray:
        """Row giving WOB(t) − W0 from ξ."""
        row = np.zeros(self.xi.size)
        for j, h in enumerate(self.harmonics):
            row[N_BASE + 2 * j] = h.amplitude
        return row

    def _full_matrix(self, sigma: int) -> np.ndarray:
        p = self.params
        n = self.xi.size
        M = np.zeros((n, n))
        M[:N_BASE, :N_BASE] = linear_model(p).A  # eq. (12), states (ϕ, Ωt, Ωb, i)
        M[WB] -= sigma * 0.5 * p.g * p.mu_d * p.Rbit * self._wob_terms() / p.Jb
        for j, h in enumerate(self.harmonics):
            w = 2.0 * math.pi * h.frequency
            s, c = N_BASE + 2 * j, N_BASE + 2 * j + 1
            M[s, c], M[c, s] = w, -w
        return M

    def _active(self, mode: Mode) -> np.ndarray:
        stick = mode is Mode.STICK
        act = self._act.get(stick)
        if act is None:
            idx = np.arange(self.xi.size)
            act = self._act[stick] = idx[idx != WB] if stick else idx
        return act

    def _flow(self, mode: Mode, armed: bool) -> Flow:
        key = (mode, armed)
        flow = self._flows.get(key)
        if flow is None:
            p = self.params
            act = self._active(mode)
            M = self._full_matrix(int(mode) if mode is not Mode.STICK else 1)[np.ix_(act, act)]
            kappa_s = 0.5 * p.g * p.mu_s * p.Rbit
            if mode is Mode.STICK:
                rows = []
                for sign in (1.0, -1.0):
                    r = -kappa_s * self._wob_terms()
                    r[PHI] += sign * p.k
                    rows.append(r[act])
                G = np.array(rows)
            else:
                r = np.zeros(self.xi.size)
                r[WB] = -float(mode) if armed else float(mode)
                G = r[act][None, :]
            flow = Flow(M, G, int(np.flatnonzero(act == WT)[0]))
            flow.early = mode is not Mode.STICK and not armed  # the bit leaves the stick band at once
            self._flows[key] = flow
        return flow

    def _equilibrium(self, mode: Mode, armed: bool) -> tuple[Flow, np.ndarray, np.ndarray, np.ndarray]:
        """The mode's flow, active states, equilibrium and switching functions there (cached per inputs)."""
        key = (mode, armed, self.voltage, self.wob)
        eq = self._eqs.get(key)
        if eq is None or eq[0] is not self._flows.get((mode, armed)):
            if len(self._eqs) > 64:
                self._eqs.clear()
            flow = self._flow(mode, armed)
            beta, g0 = self._beta_and_g0(mode, armed)
            xeq = -flow.Minv @ beta
            eq = self._eqs[key] = (flow, self._active(mode), xeq, flow.G @ xeq + g0)
        return eq

    def _beta_and_g0(self, mode: Mode, armed: bool) -> tuple[np.ndarray, np.ndarray]:
        p = self.params
        act = self._active(mode)
        beta = np.zeros(self.xi.size)
        beta[CUR] = self.voltage / p.l
        if mode is Mode.STICK:
            thr = p.cutting_torque + p.static_friction_torque(self.wob)
            g0 = np.array([-thr, -thr])
        else:
            beta[WB] = -float(mode) * (p.cutting_torque + p.dynamic_friction_torque(self.wob)) / p.Jb
            g0 = np.array([p.Dv if armed else -p.Dv])
        return beta[act], g0

    def current(self) -> Samples:
        """The state now, as one sample."""
        p = self.params
        xi = self.xi
        wob = self.wob_now()
        if self.mode is Mode.STICK:
            tob = p.k * xi[PHI]
        else:
            tob = float(self.mode) * (p.cutting_torque + p.dynamic_friction_torque(wob))
        return Samples(
            t=np.array([self.t]),
            twist=np.array([xi[PHI]]),
            top_speed=np.array([xi[WT]]),
            bit_speed=np.array([xi[WB]]),
            current=np.array([xi[CUR]]),
            top_angle=np.array([self.top_angle]),
            voltage=np.array([self.voltage]),
            wob=np.array([wob]),
            tob=np.array([tob]),
            stuck=np.array([self.mode is Mode.STICK]),
        )

    def wob_now(self, xi: np.ndarray | None = None) -> float:
        xi = self.xi if xi is None else xi
        return self.wob + float(self._wob_terms() @ xi)

    # ----------------------------------------------------------- switching
    def _settle_stick(self) -> None:
        """Apply the stick/breakaway rule at the current state (no time passes)."""
        p = self.params
        if self.mode is Mode.STICK:
            te = p.k * self.xi[PHI]
            thr = p.cutting_torque + p.static_friction_torque(self.wob_now())
            if abs(te) >= thr:
                self.mode = Mode.SLIP_FORWARD if te > 0 else Mode.SLIP_BACKWARD
                self.armed = False
                self.events += 1

    def _switch(self) -> None:
        p = self.params
        if self.mode is Mode.STICK:
            self.mode = Mode.SLIP_FORWARD if self.xi[PHI] > 0 else Mode.SLIP_BACKWARD
            self.armed = False
        elif not self.armed:
            self.armed = True
        else:
            self.dissipated_reset += 0.5 * p.Jb * self.xi[WB] ** 2
            self.xi[WB] = 0.0
            self.mode = Mode.STICK
            self._settle_stick()
        self.events += 1

    # ----------------------------------------------------------- integration
    def advance(self, t_stop: float, sample_times: np.ndarray | None = None) -> Samples:
        """Integrate to ``t_stop``; return the states at ``sample_times`` (in (t, t_stop])."""
        ts = np.zeros(0) if sample_times is None else np.asarray(sample_times, dtype=float)
        segments: list[Segment] = []  # the closed-form pieces that hold samples, sampled at the end in one go
        pos = 0
        guard = 0
        xi = self.xi
        while self.t < t_stop:
            flow, act, xeq, geq = self._equilibrium(self.mode, self.armed)
            c = flow.Vinv @ (xi[act] - xeq)  # as Flow.anchor
            span = t_stop - self.t
            found = first_event(flow, geq, c, span, self.step)
            hit = found is not None
            tau = span if found is None else found
            t_end = self.t + tau if hit else t_stop
            if pos < ts.size and ts[pos] <= t_end:
                end = pos + int(np.searchsorted(ts[pos:], t_end, side="right"))
                segments.append(Segment(pos, end, self.t, self.top_angle, flow, act, xeq, c, self.mode))
                pos = end
            state, inc = flow.end_state(tau, xeq, c)
            self.top_angle += inc
            xi[act] = state
            if self.mode is Mode.STICK:
                xi[WB] = 0.0
            self.t = t_end
            if hit:
                self._switch()
                guard += 1
                if guard > 1_000_000:
                    raise RuntimeError("switching does not terminate (Zeno behaviour)")
        return self._samples(ts[:pos], segments) if segments else Samples.concat([])

    def _samples(self, times: np.ndarray, segments: list[Segment]) -> Samples:
        """The states at ``times`` from the closed form of the segments that hold them, one flow at a time."""
        p = self.params
        counts = np.array([s.end - s.start for s in segments], dtype=np.intp)
        flows = {id(s.flow): s.flow for s in segments}
        which = np.repeat(np.array([list(flows).index(id(s.flow)) for s in segments], dtype=np.intp), counts)
        taus = times - np.repeat(np.array([s.t0 for s in segments]), counts)
        cols = np.zeros((self.xi.size + 1, times.size))  # the states, then the top angle
        for f, flow in enumerate(flows.values()):
            mine = [s for s in segments if s.flow is flow]
            n = np.array([s.end - s.start for s in mine], dtype=np.intp)
            rows = np.flatnonzero(which == f)
            lam, basis, keep = flow.sampling()
            ck = np.array([s.c[keep] for s in mine], dtype=complex)
            e = np.exp(taus[rows, None] * lam)
            e *= np.repeat(ck, n, axis=0)
            st = e.view(np.float64) @ basis
            xeq = mine[0].xeq  # one equilibrium a mode while the inputs hold, as they do within a call
            if any(s.xeq is not xeq for s in mine):
                xeq = np.repeat(np.array([s.xeq for s in mine]), n, axis=0)
            for i, a in enumerate(mine[0].act.tolist()):
                cols[a, rows] = xeq[..., i] + st[:, i]
            base = np.array([s.top_angle for s in mine]) - ck.view(np.float64) @ basis[:, -1]
            cols[-1, rows] = np.repeat(base, n) + xeq[..., flow.wt_row] * taus[rows] + st[:, -1]
        sign = np.repeat(np.array([float(s.mode) for s in segments]), counts)  # of the sliding bit's torque
        stuck = sign == float(Mode.STICK)
        full = cols[:-1].T
        wob = self.wob + full @ self._wob_terms() if self.harmonics else np.full(times.size, self.wob)
        tob = np.where(stuck, p.k * full[:, PHI], sign * (p.cutting_torque + p.dynamic_friction_torque(wob)))
        return Samples(
            t=times.copy(),
            twist=full[:, PHI],
            top_speed=full[:, WT],
            bit_speed=full[:, WB],
            current=full[:, CUR],
            top_angle=cols[-1],
            voltage=np.full(times.size, self.voltage),
            wob=wob,
            tob=tob,
            stuck=stuck,
        )


class Segment(NamedTuple):
    """A closed-form piece of the run: samples start..end − 1 lie on it, from time t0 and its anchor."""

    start: int
    end: int
    t0: float
    top_angle: float
    flow: Flow
    act: np.ndarray
    xeq: np.ndarray
    c: np.ndarray
    mode: Mode
