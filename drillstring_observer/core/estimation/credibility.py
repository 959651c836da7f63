"""Is the estimate credible? The observer's innovations judged against its noise model.

The innovation of a sample is what the observer did not predict: ν_k = y_k − Cz·ẑ_k|k−1,
with the prediction ẑ_k|k−1 = Φ·ẑ_k−1 + (Γ1 − Γ2)·u_k−1 + Γ2·u_k of the exact
discretisation (every design's filter form corrects exactly this prediction).

The reference is the design's noise model (``KalmanTuning``: measurement noise R, process
noise Qd): under it, no linear estimator predicts the outputs better than the steady-state
Kalman filter, whose innovations have the covariance S = Cz·Pp·Czᵀ + R. An estimate whose
innovations are far above S is fitting the measurements worse than the noise model allows:
the gains amplify noise (the paper's ``poles`` on noisy sensors), or the log does not fit
the rig's parameters. The test is the time-averaged normalised innovation squared
(NIS, Bar-Shalom): q = mean(νᵀ·S⁻¹·ν) / ny, with E[q] = 1 under the model. The estimate is
judged not credible when q exceeds the χ² quantile of the false-alarm probability
``FALSE_ALARM``, χ²₁₋α(ν)/ν with ν = ny·N_eff degrees of freedom; N_eff is the number of
independent samples the NIS sequence is worth (its autocorrelation summed up to the first
non-positive lag, Geyer's initial positive sequence), so correlated innovations do not
make the test stricter than it is. Nothing here is tuned to a scenario.

Only samples whose interval is the nominal period (the observer's own snapping rule) and
that lie ``settle_time`` after a (re)start of the observer are judged: the start's
steady-rotation guess is not an innovation of the noise model, and it has decayed by
``SETTLE_DECAY`` once the filter's slowest error mode has (ln 1000 time constants of the
spectral radius of F: ~1.2 s for the current variant's Kalman filter at 100 Hz).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np
from scipy.special import chdtri  # χ² quantiles; scipy.stats's import is 0.4 s of a tool's start

from drillstring_observer.core.estimation.batch import BatchObserver
from drillstring_observer.core.estimation.design import ObserverDesign
from drillstring_observer.core.estimation.discretise import scaled_discrete
from drillstring_observer.core.estimation.gains import kalman_model, kalman_steady
from drillstring_observer.core.estimation.observer import ObserverOptions, quantise_us

FALSE_ALARM = 1e-3  # probability of calling a consistent estimate not credible
SETTLE_DECAY = 1e-3  # the start's error left when innovations are judged
MAX_SETTLE = 60.0  # s: a filter slower than this is judged from this long after its start
MAX_LAG = 500  # autocorrelation lags looked at for N_eff
MIN_SAMPLES = 50  # fewer innovations than this are not judged


@dataclass(frozen=True)
class NoiseModel:
    """The prediction step and the innovation covariance of the noise model for one period
    ``dt`` [s]: Φ (n × n), Γ1, Γ2 (n × 1), Cz (ny × n), S (ny × ny, SI)."""

    dt: float
    Phi: np.ndarray
    Gam1: np.ndarray
    Gam2: np.ndarray
    C: np.ndarray
    S: np.ndarray
    output_names: tuple[str, ...]
    mode_period: float = math.inf  # s: the period of the design model's fastest oscillatory mode

    @property
    def std(self) -> np.ndarray:
        """The innovation std of each output the model predicts (rad/s, A)."""
        return np.sqrt(np.diag(self.S))


def noise_model(design: ObserverDesign, dt: float) -> NoiseModel:
    """The noise model of ``design`` (its Kalman tuning, whatever its gain) over ``dt`` s."""
    _, Phi, (G1, G2), _, _ = scaled_discrete(design.system, dt)
    _, _, _, Pp, _ = kalman_steady(design, dt)
    R = kalman_model(design, dt)[3]  # the measurement noise the Kalman design assumes
    C = design.system.Cz
    S = C @ Pp @ C.T + R
    return NoiseModel(
        dt, Phi, G1[:, 0], G2[:, 0], C, 0.5 * (S + S.T), design.system.output_names, fastest_mode_period(design)
    )


def fastest_mode_period(design: ObserverDesign) -> float:
    """The period [s] of the fastest oscillatory mode of the design's model (a torsional mode
    of the string, or the drive's: 0.33 s for Table 1's current variant, 3.1 s for its torque
    variant): inf when it has none."""
    w = np.abs(np.linalg.eigvals(design.system.Az).imag)
    return 2.0 * math.pi / float(w.max()) if w.max(initial=0.0) > 0.0 else math.inf


def settle_time(design: ObserverDesign, dt: float) -> float:
    """How long after a start the filter's slowest error mode takes to decay by
    ``SETTLE_DECAY`` [s] (at most ``MAX_SETTLE``)."""
    rho = float(np.max(np.abs(np.linalg.eigvals(design.discrete(dt).F))))
    if not rho < 1.0:
        return MAX_SETTLE
    return min(MAX_SETTLE, math.log(SETTLE_DECAY) / math.log(rho) * dt) if rho > 0 else dt


@dataclass(frozen=True)
class Credibility:
    """The verdict: ``credible`` (None: not judged, too few innovations), why, and the figures."""

    credible: bool | None
    reason: str
    samples: int
    effective_samples: float
    nis: float  # q, 1 under the noise model
    nis_bound: float  # the χ² bound q is held to
    innovation_rms: dict[str, float]
    model_std: dict[str, float]

    def values(self) -> dict:
        """The figures for summary.json (``estimate_credible``, ``credibility_reason``, ``innovations``)."""
        return {
            "estimate_credible": self.credible,
            "credibility_reason": self.reason,
            "innovations": {
                "samples": self.samples,
                "effective_samples": round(self.effective_samples, 1),
                "nis": self.nis,
                "nis_bound": self.nis_bound,
                "false_alarm": FALSE_ALARM,
                "rms": self.innovation_rms,
                "model_std": self.model_std,
            },
        }


def _tau(rho: np.ndarray) -> float:
    """1 + 2·Σρ_k over the lags up to the first that is not positive."""
    stop = np.flatnonzero(~(rho > 0))
    return max(1.0, 1.0 + 2.0 * float(rho[: stop[0] if stop.size else rho.size].sum()))


class NisStats:
    """Running statistics of a NIS sequence (bounded memory at any log length): count, sums
    of q and q², the lagged products Σ q_i·q_i+k for k = 1..``MAX_LAG`` (the last
    ``MAX_LAG`` values carried from one call to the next) and the squared innovations."""

    def __init__(self, ny: int) -> None:
        self.n, self.s1, self.s2 = 0, 0.0, 0.0
        self.lag = np.zeros(MAX_LAG)
        self.tail = np.zeros(0)
        self.sq = np.zeros(ny)

    def add(self, nis: np.ndarray, sq: np.ndarray) -> None:
        x = np.concatenate((self.tail, nis))
        new = nis.size
        m = min(MAX_LAG, x.size - 1)
        if self.tail.size == 0 and m > 0:  # every pair is new: all lags at once
            f = np.fft.rfft(x, 2 * x.size)
            self.lag[:m] += np.fft.irfft(f * np.conj(f))[1 : m + 1]
        else:
            for k in range(1, m + 1):
                lo = max(k, x.size - new)  # the later element of each pair is a new value
                self.lag[k - 1] += float(x[lo:] @ x[lo - k : x.size - k])
        self.tail = x[-MAX_LAG:]
        self.n += new
        self.s1 += float(nis.sum())
        self.s2 += float(nis @ nis)
        self.sq += sq.sum(axis=0)

    def effective_samples(self) -> float:
        """N / (1 + 2·Σρ_k): how many independent samples the sequence is worth."""
        n = self.n
        if n < 3:
            return float(n)
        mean = self.s1 / n
        var = self.s2 / n - mean * mean
        if not var > 0:
            return float(n)
        m = min(MAX_LAG, n - 1)
        rho = (self.lag[:m] / (n - np.arange(1, m + 1)) - mean * mean) / var
        return n / _tau(rho)


def effective_samples(q: np.ndarray) -> float:
    """``NisStats.effective_samples`` of a whole sequence (for a window)."""
    st = NisStats(1)
    st.add(np.asarray(q, float), np.zeros((len(q), 1)))
    return st.effective_samples()


def judge(st: NisStats, model: NoiseModel) -> Credibility:
    """The verdict on the NIS statistics ``st`` under ``model``."""
    names = model.output_names
    std = {k: float(v) for k, v in zip(names, model.std)}
    m = st.n
    if m < MIN_SAMPLES:
        return Credibility(
            None,
            f"not judged: {m} innovations (need {MIN_SAMPLES})",
            m,
            float(m),
            math.nan,
            math.nan,
            {k: math.nan for k in names},
            std,
        )
    rms = {k: float(v) for k, v in zip(names, np.sqrt(st.sq / m))}
    n_eff = st.effective_samples()
    dof = len(names) * n_eff
    q = st.s1 / m
    level = 1.0 - FALSE_ALARM
    bound = float(chdtri(dof, 1.0 - level) / dof)  # chi2.ppf(level, dof) as scipy.stats computes it, bit for bit
    worst = max(names, key=lambda k: rms[k] / std[k])
    fig = (
        f"innovation RMS of the {worst.replace('_', ' ')} {rms[worst]:.3g} is {rms[worst] / std[worst]:.1f}x "
        f"the noise model's {std[worst]:.3g}"
    )
    if model.dt >= model.mode_period:
        # fewer than one sample per period of a mode the model holds: the samples alias it, and the noise model's own
        # one-step prediction is then so loose that no innovation looks surprising (a stiff lab string at 10 Hz: the
        # estimate 9 rad/s off, the NIS test passed). Nyquist (two samples) would be stricter than the estimates need:
        # the same string at 3.3 samples per period (20 Hz) is estimated to 0.13 rad/s (bench/robustness.py).
        why = (
            f"estimate not credible: a sample every {model.dt:.3g} s is longer than the period of the rig model's "
            f"fastest oscillation ({model.mode_period:.3g} s, string or drive), which the samples alias; {fig}"
        )
        return Credibility(False, why, m, n_eff, q, bound, rms, std)
    if q > bound:
        why = (
            f"estimate not credible: {fig}; mean NIS {q:.3g} > {bound:.3g} "
            f"(chi-square bound at false alarm {FALSE_ALARM:g}, {n_eff:.0f} effective samples)"
        )
        return Credibility(False, why, m, n_eff, q, bound, rms, std)
    return Credibility(
        True,
        f"innovations consistent with the noise model: {fig}; mean NIS {q:.3g} <= {bound:.3g}",
        m,
        n_eff,
        q,
        bound,
        rms,
        std,
    )


class InnovationMonitor:
    """The innovations of an observer's filtered estimates, fed in order (chunks of a log,
    or one sample at a time live): ``feed`` takes stamps (N,) int ns, inputs (N,), outputs
    (N, ny) and the filtered estimates (N, n) (NaN rows: skipped), carrying the last sample
    from one call to the next. ``window`` [s]: judge only the newest innovations (live);
    None: the whole log (running statistics, bounded memory)."""

    def __init__(
        self,
        design: ObserverDesign,
        nominal: float,
        timeout: float = 1.0,
        jitter: float = 0.05,
        window: float | None = None,
    ) -> None:
        self.model = noise_model(design, nominal)
        self.settle = settle_time(design, nominal)
        self.Sinv = np.linalg.inv(self.model.S)
        self.ny = self.model.C.shape[0]
        self.nominal_ns, self.jitter_ns = nominal * 1e9, jitter * nominal * 1e9
        self.timeout_ns = timeout * 1e9
        self.prev: tuple[int, float, np.ndarray] | None = None  # last usable (t, u, z)
        self.seg_start: int | None = None
        keep = None if window is None else max(MIN_SAMPLES, int(round(window / nominal)))
        self.recent: deque[tuple[float, np.ndarray]] | None = None if keep is None else deque(maxlen=keep)
        self.stats = NisStats(self.ny)
        self.pending: deque[tuple] = deque(
            maxlen=None if keep is None else keep + 1
        )  # ``step``'s samples, not yet judged

    def feed(self, t_ns, u, y, z) -> int:
        """Take the next samples; the number of innovations judged among them."""
        t_ns = np.atleast_1d(np.asarray(t_ns, dtype=np.int64))
        u = np.asarray(u, dtype=float).reshape(-1)
        y = np.asarray(y, dtype=float).reshape(t_ns.size, -1)
        z = np.asarray(z, dtype=float).reshape(t_ns.size, -1)
        ok = np.flatnonzero(np.all(np.isfinite(z), axis=1))
        if ok.size == 0:
            return 0
        t, uu, yy, zz = t_ns[ok], u[ok], y[ok], z[ok]
        if self.prev is not None:
            t = np.concatenate(([self.prev[0]], t))
            uu = np.concatenate(([self.prev[1]], uu))
            zz = np.vstack([self.prev[2][None, :], zz])
            yy = np.vstack([np.full((1, yy.shape[1]), np.nan), yy])
        self.prev = (int(t[-1]), float(uu[-1]), zz[-1].copy())
        dt = np.diff(t).astype(float)
        starts = np.flatnonzero(np.abs(dt) > self.timeout_ns) + 1  # the observer restarts there
        first = t[0] if self.seg_start is None else self.seg_start
        seg_t = np.concatenate(([first], t[starts]))
        mark = np.zeros(t.size, np.int64)
        mark[starts] = 1
        since = t - seg_t[np.cumsum(mark)]
        self.seg_start = int(seg_t[-1])
        k = np.flatnonzero((np.abs(dt - self.nominal_ns) <= self.jitter_ns) & (since[1:] >= self.settle * 1e9))
        if k.size == 0:
            return 0
        mdl = self.model
        zp = zz[k] @ mdl.Phi.T + np.outer(uu[k], mdl.Gam1 - mdl.Gam2) + np.outer(uu[k + 1], mdl.Gam2)
        e = yy[k + 1] - zp @ mdl.C.T
        nis = np.einsum("ij,jk,ik->i", e, self.Sinv, e) / self.ny
        if self.recent is None:
            self.stats.add(nis, e * e)
        else:
            self.recent.extend(zip(nis.tolist(), e * e))
        return int(k.size)

    def step(self, t_ns: int, u: float, y, z: np.ndarray) -> None:
        """One accepted sample of a streaming observer (stamp ns, input, outputs, its
        filtered estimate, kept by reference: the observer makes a new array each step);
        judged with the others, vectorised, at the next ``judge`` (a live node's per-sample
        cost is one append)."""
        self.pending.append((t_ns, u, y, z))

    def _take_pending(self) -> None:
        if not self.pending:
            return
        rows = list(self.pending)
        self.pending.clear()
        self.feed(
            np.array([r[0] for r in rows], dtype=np.int64),
            np.array([r[1] for r in rows], dtype=float),
            np.array([r[2] for r in rows], dtype=float),
            np.array([r[3] for r in rows], dtype=float),
        )

    def judge(self) -> Credibility:
        """The verdict on the innovations (the whole log, or the newest ``window`` s)."""
        self._take_pending()
        if self.recent is None:
            return judge(self.stats, self.model)
        st = NisStats(self.ny)
        if self.recent:
            st.add(np.array([q for q, _ in self.recent]), np.array([s for _, s in self.recent]))
        return judge(st, self.model)


class LogCredibility:
    """The credibility of an ``Analyzer``'s estimate, fed its parts in order. It judges the
    causal filter of the design (what the live node runs): a filter's estimates are the
    part's own; behind a smoother, whose estimates are not predictions, the same filter runs
    again on the part's samples (~7 M samples/s)."""

    def __init__(self, analyzer) -> None:
        self.an = analyzer
        self.monitor: InnovationMonitor | None = None
        self.filter: BatchObserver | None = None

    def feed(self, part) -> None:
        an = self.an
        if not an.estimated or part is None or not part.signals.t_ns.size:
            return
        sig = part.signals
        u, y = sig.observer_io(an.variant)
        if self.monitor is None:
            opts = ObserverOptions(sample_period=an.period, timeout=an.cfg.timeout)
            self.monitor = InnovationMonitor(an.design, quantise_us(an.period), opts.timeout, opts.jitter)
            if an.smoother is not None:
                self.filter = BatchObserver(an.design, an.params, opts)
        z = part.z if self.filter is None else self.filter.feed(sig.t_ns, u, y).z
        self.monitor.feed(sig.t_ns, u, y, z)

    def verdict(self) -> Credibility | None:
        """The verdict on the whole log's innovations (None without an estimate)."""
        return None if self.monitor is None else self.monitor.judge()
