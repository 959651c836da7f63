"""What the report figure draws, gathered chunk by chunk in bounded memory (file adapter).

``Plot`` takes every part of a pass: the whole-log curves as min/max envelopes
(``Envelope``, at most ``PLOT_BUCKETS`` buckets a curve), the detector's window statistics
as a ``StatsTrack`` (at most about ``OVERVIEW_BUCKETS`` buckets), and the raw
samples of the worst stretch (``Zoom``: a ring of the last ``ZOOM_MAX_SPAN`` seconds, copied
out when a window with a higher SSI than any before completes). Input samples the observer
skipped are kept out of every curve (NaN).
"""

from __future__ import annotations

import math

import numpy as np

from drillstring_observer.core.analysis import Part
from drillstring_observer.core.detection import WindowStats

PLOT_BUCKETS = 2000  # a long log is drawn as its min/max envelope over this many time buckets
OVERVIEW_BUCKETS = 400  # buckets of the detector's windows in the overview of a long log
ZOOM_PERIODS = 5.0  # the zoomed panel shows this many stick-slip periods before the worst window's end
ZOOM_DEFAULT_SPAN = 20.0  # s, when no period is known
ZOOM_MIN_SPAN = 1.0  # s
ZOOM_MAX_SPAN = 120.0  # s
ZOOM_MAX_SAMPLES = 200_000
SEVERITY_LEVEL = {"none": 0, "mild": 1, "severe": 2}


class Envelope:
    """A series reduced, as it comes, to the min and max of equal runs of samples (sized for
    ``buckets`` runs over ``total`` samples): at a figure's resolution the same picture
    (every stop and every peak stays), at a fraction of the memory; a short series is kept
    as it is."""

    def __init__(self, total: int, buckets: int = PLOT_BUCKETS) -> None:
        self.width = 1 if total <= 10 * buckets else -(-total // buckets)
        self.parts: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = []  # (t edge, t mid, min, max)
        self.carry = (np.zeros(0), np.zeros(0))

    @property
    def raw(self) -> bool:
        """Whether the series is kept sample by sample."""
        return self.width == 1

    def add(self, t: np.ndarray, y: np.ndarray) -> None:
        t = np.asarray(t, dtype=float)
        y = np.asarray(y, dtype=float)
        if self.width == 1:
            self.parts.append((t, t, y, y))
            return
        t = np.concatenate([self.carry[0], t])
        y = np.concatenate([self.carry[1], y])
        full = t.size // self.width * self.width
        if full:
            self._reduce(t[:full], y[:full])
        self.carry = (t[full:], y[full:])

    def _reduce(self, t: np.ndarray, y: np.ndarray) -> None:
        edges = np.arange(0, t.size, self.width)
        mid = edges + np.diff(np.append(edges, t.size)) // 2
        with np.errstate(invalid="ignore"):
            self.parts.append((t[edges], t[mid], np.fmin.reduceat(y, edges), np.fmax.reduceat(y, edges)))

    def _flush(self) -> None:
        if self.carry[0].size:
            self._reduce(*self.carry)
            self.carry = (np.zeros(0), np.zeros(0))

    def bands(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(time of each bucket's middle, min, max); a raw series has min = max = the value."""
        self._flush()
        if not self.parts:
            return np.zeros(0), np.zeros(0), np.zeros(0)
        return tuple(np.concatenate([p[k] for p in self.parts]) for k in (1, 2, 3))

    def result(self) -> tuple[np.ndarray, np.ndarray]:
        """The series as (t, y): a raw one as it is, a reduced one as the min at each bucket's
        start and the max at its middle."""
        self._flush()
        if not self.parts:
            return np.zeros(0), np.zeros(0)
        if self.width == 1:
            return np.concatenate([p[0] for p in self.parts]), np.concatenate([p[2] for p in self.parts])
        t = np.concatenate([np.column_stack([p[0], p[1]]).ravel() for p in self.parts])
        y = np.concatenate([np.column_stack([p[2], p[3]]).ravel() for p in self.parts])
        return t, y


def envelope(t: np.ndarray, y: np.ndarray, buckets: int = PLOT_BUCKETS) -> tuple[np.ndarray, np.ndarray]:
    """``Envelope`` of a whole series."""
    env = Envelope(t.size, buckets)
    env.add(t, y)
    return env.result()


class StatsTrack:
    """The detector's window statistics over the whole log in at most about ``buckets``
    buckets of equal runs of windows (the run fixed from the first two windows and the
    log's expected length): each bucket holds its time span, the min/mean/max of the SSI
    and of the stuck share, the lowest and highest bit speed, the mean bit and surface
    speeds, and the worst severity level (0 none, 1 mild, 2 severe). The windows span
    several stick-slip periods, so a long log drawn from them shows no false beating."""

    MEAN = ("ssi", "sf", "bmean", "smean")

    def __init__(self, total: int = 0, sample_period: float | None = None, buckets: int = OVERVIEW_BUCKETS) -> None:
        self.total = total
        self.sample_period = sample_period
        self.buckets = buckets
        self.width: int | None = None
        self.pending: list[WindowStats] = []
        self.parts: list[dict[str, np.ndarray]] = []

    def __len__(self) -> int:
        return sum(p["t0"].size for p in self.parts) + (1 if self.pending else 0)

    def add(self, stats: list[WindowStats]) -> None:
        self.pending.extend(stats)
        if self.width is None:
            if len(self.pending) < 2:
                return
            block = self.pending[1].time - self.pending[0].time
            if self.total and self.sample_period and block > 0:
                expected = self.total * self.sample_period / block
            else:
                expected = len(self.pending)
            self.width = max(1, -(-int(expected) // self.buckets))
        n = len(self.pending) // self.width * self.width
        if n:
            self.parts.append(self._reduce(self.pending[:n], self.width))
            self.pending = self.pending[n:]

    @staticmethod
    def _reduce(stats: list[WindowStats], width: int) -> dict[str, np.ndarray]:
        rows = np.array(
            [
                (
                    s.time,
                    s.ssi,
                    s.stick_fraction,
                    s.min_bit_speed,
                    s.max_bit_speed,
                    s.mean_bit_speed,
                    s.mean_surface_speed,
                    SEVERITY_LEVEL.get(s.severity, 0),
                )
                for s in stats
            ],
            dtype=float,
        )
        r = rows.reshape(-1, width, rows.shape[1])
        col = dict(zip(("t", "ssi", "sf", "bmin", "bmax", "bmean", "smean", "level"), np.moveaxis(r, 2, 0)))
        out = {"t0": col["t"][:, 0], "t1": col["t"][:, -1], "level": col["level"].max(axis=1)}
        with np.errstate(invalid="ignore", divide="ignore"):
            for k in StatsTrack.MEAN:
                v = col[k]
                ok = np.isfinite(v)
                out[k] = np.where(ok, v, 0.0).sum(axis=1) / ok.sum(axis=1)
            for k in ("ssi", "sf"):
                out[k + "_lo"] = np.fmin.reduce(col[k], axis=1)
                out[k + "_hi"] = np.fmax.reduce(col[k], axis=1)
            out["bmin"] = np.fmin.reduce(col["bmin"], axis=1)
            out["bmax"] = np.fmax.reduce(col["bmax"], axis=1)
        return out

    def series(self) -> dict[str, np.ndarray]:
        """t (bucket middles), t0, t1, ssi/sf with _lo and _hi, bmin, bmax, bmean, smean,
        level; NaN where a bucket had no value."""
        parts = list(self.parts)
        if self.pending:
            parts.append(self._reduce(self.pending, len(self.pending)))
        keys = (
            "t0",
            "t1",
            "level",
            "ssi",
            "sf",
            "bmean",
            "smean",
            "ssi_lo",
            "ssi_hi",
            "sf_lo",
            "sf_hi",
            "bmin",
            "bmax",
        )
        out = {k: np.concatenate([p[k] for p in parts]) if parts else np.zeros(0) for k in keys}
        out["t"] = 0.5 * (out["t0"] + out["t1"])
        return out


class Zoom:
    """The raw samples of the worst stretch: ``ZOOM_PERIODS`` stick-slip periods up to the
    end of the window with the highest SSI (``ZOOM_DEFAULT_SPAN`` when no window has a
    period; the log's start when there is no window at all), from a ring of the last
    ``ZOOM_MAX_SPAN`` seconds."""

    def __init__(self) -> None:
        self.ring: dict[str, np.ndarray] | None = None
        self.best: dict[str, np.ndarray] | None = None
        self.best_ssi: tuple[bool, bool, float] = (False, False, -math.inf)
        self.stat: WindowStats | None = None
        self.span = (math.nan, math.nan)

    def add(self, t: np.ndarray, series: dict[str, np.ndarray | None], stats: list[WindowStats]) -> None:
        cur = {"t": t, **{k: v for k, v in series.items() if v is not None}}
        if self.ring is None or set(self.ring) != set(cur):
            buf = cur
        else:
            buf = {k: np.concatenate([self.ring[k], cur[k]]) for k in cur}
        if self.best is None and buf["t"].size:  # the start, until a window says better
            self._capture(buf, float(buf["t"][0]), float(buf["t"][0]) + ZOOM_DEFAULT_SPAN)
        top = max((s for s in stats if math.isfinite(s.ssi)), key=_rank, default=None)
        if top is not None and _rank(top) > self.best_ssi:
            self.best_ssi, self.stat = _rank(top), top
            span = ZOOM_PERIODS * top.period if math.isfinite(top.period) and top.period > 0 else ZOOM_DEFAULT_SPAN
            span = min(max(span, ZOOM_MIN_SPAN), ZOOM_MAX_SPAN)
            self._capture(buf, max(top.time - span, float(buf["t"][0])), top.time)
        tb = buf["t"]
        if tb.size:
            lo = max(int(np.searchsorted(tb, tb[-1] - ZOOM_MAX_SPAN)), tb.size - ZOOM_MAX_SAMPLES)
            self.ring = {k: v[max(lo, 0) :] for k, v in buf.items()}

    def _capture(self, buf: dict[str, np.ndarray], a: float, b: float) -> None:
        tb = buf["t"]
        lo, hi = int(np.searchsorted(tb, a)), int(np.searchsorted(tb, b, side="right"))
        self.best = {k: v[lo:hi].copy() for k, v in buf.items()}
        self.span = (a, b)


def _rank(st: WindowStats) -> tuple[bool, bool, float]:
    """The worst window: stick-slip the detector classed first (a window before any is, the
    wind-up from rest, has a high SSI of a bit that has not turned), with a measured period
    (whole cycles to show), then the highest SSI."""
    return (st.severity != "none", math.isfinite(st.period) and st.period > 0, st.ssi)


class Plot:
    """The report figure's data, gathered chunk by chunk: whole-log envelopes, the window
    statistics and the zoomed stretch (SI units, absolute times in s)."""

    def __init__(self, total: int) -> None:
        self.total = total
        self.series: dict[str, Envelope] = {}
        self.stats: StatsTrack | None = None
        self.zoom = Zoom()
        self.t0: float | None = None
        self.t1 = 0.0
        self.states: list[tuple[float, int]] = []  # (time s, rig state code) where the state changes

    def _add(self, name: str, t: np.ndarray, y: np.ndarray | None) -> None:
        if y is None:
            return
        self.series.setdefault(name, Envelope(self.total)).add(t, y)

    def add(self, part: Part, names: tuple[str, ...]) -> None:
        sig = part.signals
        t = sig.t
        if t.size:
            self.t0 = float(t[0]) if self.t0 is None else self.t0
            self.t1 = float(t[-1])
        if self.stats is None:
            dt = float(np.median(np.diff(t[:1000]))) if t.size > 1 else None
            self.stats = StatsTrack(self.total, dt)
        skipped = part.reason != 0 if part.reason is not None else None

        def shown(y):  # an input sample the observer skipped is not drawn
            if y is None or skipped is None or not skipped.any():
                return y
            return np.where(skipped, np.nan, y)

        curves = {
            "surface": shown(sig.surface_speed),
            "voltage": shown(sig.motor_voltage),
            "surface_torque": shown(sig.surface_torque),
            "bit_true": sig.bit_speed_true,
            "bit_measured": sig.bit_speed_measured,
            "tob_true": sig.torque_on_bit_true,
            "tob_measured": sig.torque_on_bit,
            "wob": sig.weight_on_bit,
        }
        if part.z is not None:
            curves["bit_est"] = part.z[:, names.index("bit_speed")]
            curves["tob_est"] = part.z[:, names.index("torque_on_bit")]
        for name, y in curves.items():
            self._add(name, t, y)
        self.stats.add(part.stats)
        self.zoom.add(t, curves, part.stats)
        if part.states is not None and part.states.size:
            codes = part.states
            at = np.flatnonzero(np.r_[not self.states or self.states[-1][1] != codes[0], codes[1:] != codes[:-1]])
            self.states.extend(zip(t[at].tolist(), codes[at].tolist()))

    def add_stats(self, stats: list[WindowStats]) -> None:
        """The window statistics completed after the last part (``Analyzer.finish``)."""
        if self.stats is None:
            self.stats = StatsTrack(self.total)
        self.stats.add(stats)


def spans(phases: list[tuple[float, float]], duration: float, buckets: int = PLOT_BUCKETS) -> list[tuple[float, float]]:
    """Stick phases to shade, those closer than a bucket merged (24 h holds ~20 000 phases)."""
    if len(phases) <= buckets:
        return phases
    gap = duration / buckets
    out = [list(phases[0])]
    for a, b in phases[1:]:
        if a - out[-1][1] < gap:
            out[-1][1] = b
        else:
            out.append([a, b])
    return [tuple(p) for p in out]
