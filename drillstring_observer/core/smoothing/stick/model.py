"""The model of the stick/slip-aware smoother: its parameters (``StickConfig``), the stuck
intervals found from a bit-speed estimate, and the discrete model of one interval in scaled
coordinates (``StickModel``: the Kalman model with the mode-dependent Tob walk, the edge bump and
the two pseudo-measurements of a stuck bit). ``smoother`` runs the passes over it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from drillstring_observer.core.estimation import ObserverDesign, kalman_model, van_loan
from drillstring_sim.core.params import DrillStringParams


@dataclass(frozen=True)
class StickConfig:
    """Parameters of the stick/slip-aware pass (fractions scale them to the rig)."""

    speed_fraction: float = 0.05  # stuck below this × the mean surface speed
    min_fraction: float = 0.04  # runs shorter than this × the stick-slip period dropped
    slide_walk: float = 0.3  # × tuning.tob_walk while sliding
    stuck_walk: float = 30.0  # × tuning.tob_walk while stuck
    jump_fraction: float = 0.3  # σ of the Tob bump at the edges, × mean |Tob|
    pseudo_fraction: float = 1e-3  # σ of the pseudo-measurements, × mean speed / mean |Tob|
    shift_fraction: float = 0.06  # edges move within ± this × the period
    refinements: int = 1
    reuse_tol: float = 1e-9  # a run reuses a stored covariance schedule whose start is this close (× max|P̄|)
    fine_fraction: float = 0.005  # the pass runs on a grid of at most this × the period (``stick_fine``)
    fine_max: int = 1  # at most this many fine rows per sample interval (1: the sample grid; opt-in, --fine-grid)


TORQUE_FINE = 0.01  # s: at this interval or finer the torque variant's pass uses TORQUE_STICK
TORQUE_STICK = StickConfig(slide_walk=0.01, shift_fraction=0.1)  # tuned on voltage-step seed 1, 100 Hz


def default_config(design: ObserverDesign, h: float) -> StickConfig:
    """The pass's default parameters for the design's variant and interval ``h`` [s].

    Current variant: ``StickConfig()`` at every rate. Torque variant: at h ≤ ``TORQUE_FINE``
    ``TORQUE_STICK``, a 30× smaller Tob walk while sliding and edges moved within ±0.1·T̄
    (measured: 0.054 rad/s / 107 N·m on voltage-step at 100 Hz against 0.122 / 169 with
    ``StickConfig()``; ``bench/torque_tuning.py``); from ``TORQUE_FINE`` to 10·``TORQUE_FINE``
    both move log-linearly in h to the common defaults, which 10 Hz keeps (better at 50 Hz
    than either end; at 20 Hz neither beats the linear smoother: ``bench/RESULTS.md``).
    """
    base = StickConfig()
    if design.system.input_name != "surface_torque" or not h > 0:
        return base
    a = min(1.0, max(0.0, math.log10(h / TORQUE_FINE)))  # 0 at ≤ 100 Hz, 1 at ≤ 10 Hz
    fine = TORQUE_STICK
    return replace(
        base,
        slide_walk=fine.slide_walk ** (1 - a) * base.slide_walk**a,
        shift_fraction=fine.shift_fraction ** (1 - a) * base.shift_fraction**a,
    )


def runs_of(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(starts, ends) of the runs of True in ``mask`` (ends exclusive)."""
    d = np.diff(np.concatenate(([0], mask.astype(np.int8), [0])))
    return np.flatnonzero(d == 1), np.flatnonzero(d == -1)


def stuck_mask(bit: np.ndarray, surface: np.ndarray, h: float, cfg: StickConfig) -> tuple[np.ndarray, float]:
    """Stuck samples from a bit-speed estimate, and the stick-slip period [s] (NaN if none)."""
    mean = float(np.mean(np.abs(surface)))
    st = bit < cfg.speed_fraction * mean
    a, b = runs_of(st)
    if a.size < 3:
        return np.zeros_like(st), float("nan")
    period = float(np.median(np.diff(a))) * h
    short = max(1, int(round(cfg.min_fraction * period / h)))
    # fill short sliding gaps, then drop short stuck runs
    ga, gb = runs_of(~st)
    for x, y in zip(ga.tolist(), gb.tolist()):
        if x > 0 and y < st.size and y - x < short:
            st[x:y] = True
    a, b = runs_of(st)
    for x, y in zip(a.tolist(), b.tolist()):
        if y - x < short:
            st[x:y] = False
    return st, period


@dataclass(eq=False)  # identity: caches are keyed by the model
class StickModel:
    """The discrete model of the stick/slip-aware pass for one interval, scaled coordinates
    (``build``): the transition, input gains, the slide and stuck process noises, the breakaway
    bump, the measurement and pseudo-measurement models, and the schedules and finer grids it
    caches."""

    n: int
    ny: int
    Phi: np.ndarray
    Ga: np.ndarray
    Gb: np.ndarray
    Q: tuple[np.ndarray, np.ndarray]  # slide, stuck
    bump: np.ndarray
    C: np.ndarray
    R: np.ndarray
    Hp: np.ndarray
    Rp: np.ndarray
    Hall: np.ndarray
    Rall: np.ndarray
    reuse_tol: float
    mean_speed: float
    mean_tob: float
    templates: dict = field(
        default_factory=dict
    )  # covariance schedules of the edge refinement, by (edge, D[, pattern])
    every: int = 1  # real measurements every this many rows (``fine``)
    fine: dict = field(
        default_factory=dict
    )  # the models of the finer grids, by rows per interval (``fine.fine_model``)

    @classmethod
    def build(
        cls,
        design: ObserverDesign,
        params: DrillStringParams,
        h: float,
        cfg: StickConfig,
        mean_speed: float,
        mean_tob: float,
    ) -> StickModel:
        sys_ = design.system
        s = sys_.state_scale
        n, ny = sys_.n, sys_.ny
        Phi, (G1, G2), Qd, R = kalman_model(design, h)
        names = sys_.state_names
        ib, it, iphi = names.index("bit_speed"), names.index("torque_on_bit"), names.index("twist")
        qt = np.zeros((n, n))
        qt[it, it] = design.tuning.tob_walk
        Qwalk = van_loan(sys_.Az, qt, h)
        Qs = (Qd - Qwalk) / np.outer(s, s)
        Qw = Qwalk / np.outer(s, s)
        bump = np.zeros((n, n))
        bump[it, it] = (cfg.jump_fraction * mean_tob / s[it]) ** 2
        C = sys_.Cz * s[None, :]
        H = np.zeros((2, n))
        H[0, ib] = 1.0
        H[1, it], H[1, iphi], H[1, ib] = 1.0, -params.k, params.Cb
        Hp = H * s[None, :]
        Rp = np.diag([(cfg.pseudo_fraction * mean_speed) ** 2, (cfg.pseudo_fraction * mean_tob) ** 2])
        Rall = np.zeros((ny + 2, ny + 2))
        Rall[:ny, :ny] = R
        Rall[ny:, ny:] = Rp
        return cls(
            n=n,
            ny=ny,
            Phi=Phi / s[:, None] * s[None, :],
            Ga=((G1 - G2)[:, 0]) / s,
            Gb=G2[:, 0] / s,
            Q=(Qs + cfg.slide_walk * Qw, Qs + cfg.stuck_walk * Qw),
            bump=bump,
            C=C,
            R=R,
            Hp=Hp,
            Rp=Rp,
            Hall=np.vstack([C, Hp]),
            Rall=Rall,
            reuse_tol=cfg.reuse_tol,
            mean_speed=mean_speed,
            mean_tob=mean_tob,
        )


def stick_model(
    design: ObserverDesign, params: DrillStringParams, h: float, cfg: StickConfig, u, y, xs_lin
) -> StickModel:
    """The model of a uniform segment, scaled to its mean surface speed and mean |T̂ob|."""
    it = design.system.state_names.index("torque_on_bit")
    return StickModel.build(
        design, params, h, cfg, float(np.mean(np.abs(y[:, 0]))), float(np.mean(np.abs(xs_lin[:, it])))
    )


def filled(a: np.ndarray) -> np.ndarray:
    """``a`` (N,) or (N, m) with its non-finite entries linearly interpolated, per column."""
    a = np.array(a, dtype=float)
    for col in a.reshape(a.shape[0], -1).T if a.ndim > 1 else [a]:
        bad = ~np.isfinite(col)
        if bad.any() and not bad.all():
            col[bad] = np.interp(np.flatnonzero(bad), np.flatnonzero(~bad), col[~bad])
    return a
