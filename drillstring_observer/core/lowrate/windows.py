"""The surface indicators of whole windows of samples (numbers only): the spreads of torque and rpm, the bit's
SSI estimated from the torque swing through the string, its class, and the downhole tool's where a log has one.

Per window (``IndicatorConfig``):

* torque spread index ``tsi`` = (Tmax − Tmin) / Tavg of the surface torque (an operator's surface index over 3 s;
  here over the window stated), from the raw samples or from the per-interval MIN/MAX/AVG channels;
* rpm spread = (Ωmax − Ωmin) / Ωavg of the surface speed, the same way;
* the bit's speed swing ΔΩb = ΔT·sin(ωτ)/Z − ΔΩs·cos(ωτ) (``string_depth``: the first mode of a pipe with the
  collars at its end; the second term is the top's own swing, which a stiff drive holds near zero), and the bit's
  SSI = ΔΩb / (2·Ωavg) (the detector's (max − min) / (2·mean), the mean bit speed being the surface's over whole
  cycles): ``severe`` (the bit stopping) from ``severe_ssi``, ``mild`` from ``mild_ssi``, else ``none``;
* an averaged channel keeps |sinc(πa/P)| of a swing of period P: the swing is divided by it where it keeps at least
  ``min_attenuation``; below that, or with no period to correct for, the SSI is a lower bound (``lower_bound``).

Where the bit stops the linear relation no longer holds (the bit cannot turn backwards): its SSI is then only the
evidence that the bit stops, and the class is what the figure means.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from drillstring_observer.core.detection.rig_state import ON_BOTTOM, ROTATING_STATES
from drillstring_observer.core.lowrate.config import IndicatorConfig, attenuation
from drillstring_observer.core.lowrate.string_depth import string_at
from drillstring_sim.core.params import Geometry

CLASSES = ("none", "mild", "severe")
UNCLASSIFIED, NONE, MILD, SEVERE = -1, 0, 1, 2
ON_BOTTOM_GAP = 1.0  # m: the bit this close to the hole's depth is on bottom (a log with depths and no WOB)
TRIP = 1.0  # m: a bit that rises more than this within a window is tripping, not drilling

# a rig recorder's channels (issue 25): one name as a map's signal and as a ``Signals`` field
RECORDER_SIGNALS = (
    "surface_torque_min",
    "surface_torque_max",
    "surface_speed_min",
    "surface_speed_max",
    "bit_depth",
    "hole_depth",
    "bit_speed_min",
    "bit_speed_max",
    "bit_speed_pp",
)
# the columns the indicators take from a log's signals (``Signals`` field names)
COLUMNS = ("surface_speed", "surface_torque", "bit_speed_measured", *RECORDER_SIGNALS)


@dataclass
class IndicatorRows:
    """Complete windows, one row each (NaN where a figure is not known)."""

    start_ns: np.ndarray
    end_ns: np.ndarray
    samples: np.ndarray
    on_bottom: np.ndarray  # bool: counted (rotating on bottom, or rotating where on/off bottom is not known)
    depth_m: np.ndarray
    period_s: np.ndarray  # the string's first mode at the depth
    tsi: np.ndarray
    rpm_spread: np.ndarray
    bit_ssi: np.ndarray
    lower_bound: np.ndarray  # bool: the bit SSI is a lower bound (an attenuating average)
    cls: np.ndarray  # int8: CLASSES index, UNCLASSIFIED
    measured_ssi: np.ndarray  # the downhole tool's SSI over the window
    mean_speed: np.ndarray  # rad/s, surface
    resolved_period_s: np.ndarray  # from the torque's crossings, where the samples resolve it
    tripping: np.ndarray  # bool: the bit rose more than TRIP in the window (not counted)

    @classmethod
    def concat(cls, parts: list[IndicatorRows]) -> IndicatorRows:
        names = cls.__dataclass_fields__
        if not parts:
            kinds = {"start_ns": np.int64, "end_ns": np.int64, "samples": np.int64, "cls": np.int8}
            kinds |= dict.fromkeys(("on_bottom", "lower_bound", "tripping"), bool)
            return cls(**{k: np.zeros(0, kinds.get(k, float)) for k in names})
        return cls(**{k: np.concatenate([getattr(p, k) for p in parts]) for k in names})

    def select(self, rows) -> IndicatorRows:
        return IndicatorRows(**{k: v[rows] for k, v in vars(self).items()})

    def __len__(self) -> int:
        return int(self.start_ns.size)


def _reduce(ufunc, v: np.ndarray, starts: np.ndarray) -> np.ndarray:
    return ufunc.reduceat(v, starts) if v.size else np.zeros(0)


def _mean(v: np.ndarray, starts: np.ndarray) -> np.ndarray:
    ok = np.isfinite(v)
    n = _reduce(np.add, ok.astype(float), starts)
    s = _reduce(np.add, np.where(ok, v, 0.0), starts)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(n > 0, s / np.maximum(n, 1), np.nan)


def _extremes(cols: dict, name: str, starts: np.ndarray) -> tuple[np.ndarray, np.ndarray, bool]:
    """Per window (max, min) of a signal: of its MAX/MIN channels where the log has them (True), else of its
    samples (False)."""
    hi, lo = cols.get(f"{name}_max"), cols.get(f"{name}_min")
    raw = cols[name] if cols.get(name) is not None else np.full(cols["t_ns"].size, np.nan)
    hi = raw if hi is None else hi
    lo = raw if lo is None else lo
    with np.errstate(invalid="ignore"):
        return _reduce(np.fmax, hi, starts), _reduce(np.fmin, lo, starts), cols.get(f"{name}_max") is not None


def _swing(pp: np.ndarray, extremes: bool, average_s: float, period: np.ndarray, cfg: IndicatorConfig, dt: float):
    """The swing corrected for an averaging channel, and where it is only a lower bound: an average that keeps
    less than ``min_attenuation``, or raw samples further apart than half the period (the swing aliased)."""
    if extremes:
        return pp, np.zeros(pp.size, bool)
    with np.errstate(invalid="ignore"):
        aliased = dt > 0.5 * period
    if average_s <= 0:
        return pp, aliased
    keep = np.array([attenuation(average_s, p) for p in period]) if pp.size else np.zeros(0)
    ok = keep >= cfg.min_attenuation
    return np.where(ok, pp / np.where(ok, keep, 1.0), pp), ~ok | aliased


def _bottom(
    cols: dict, states: np.ndarray, starts: np.ndarray, cfg: IndicatorConfig, source: str
) -> tuple[np.ndarray, np.ndarray]:
    """Windows counted: ``on_bottom_share`` of their samples rotating on bottom (``source`` says how the log tells
    it: ``wob``, ``depth`` (the bit within ON_BOTTOM_GAP of the hole's depth) or ``rotating`` (neither: every
    rotating sample counts; the summary says so)), and the bit not rising (tripping)."""
    bit, hole = cols.get("bit_depth"), cols.get("hole_depth")
    if source == "wob":
        on = states == ON_BOTTOM
    elif source == "depth":
        assert bit is not None and hole is not None
        with np.errstate(invalid="ignore"):
            on = np.isin(states, ROTATING_STATES) & (hole - bit <= ON_BOTTOM_GAP)
    else:
        on = np.isin(states, ROTATING_STATES)
    count = np.diff(np.append(starts, states.size))
    counted = _reduce(np.add, on.astype(float), starts) / np.maximum(count, 1) >= cfg.on_bottom_share
    tripping = np.zeros(starts.size, bool)
    if bit is not None:
        with np.errstate(invalid="ignore"):
            rise = _reduce(np.fmax, bit, starts) - _reduce(np.fmin, bit, starts)
            last, first = bit[np.append(starts[1:], bit.size) - 1], bit[starts]
            tripping = (rise > TRIP) & (last < first)  # the bit went up
    return counted & ~tripping, tripping


def bottom_source(has_wob: bool, has_depths: bool) -> str:
    """How a log tells on from off bottom: its WOB, else its bit and hole depths, else not at all."""
    return "wob" if has_wob else ("depth" if has_depths else "rotating")


def _crossing_period(t: np.ndarray, v: np.ndarray, per_period: float) -> float:
    """The period of ``v`` from its upward crossings of its mean (a band of a quarter of its spread: noise makes
    none), where the samples resolve it (at least 4 per period) and two crossings lie in the window."""
    ok = np.isfinite(v)
    if per_period < 4 or ok.sum() < 8:
        return math.nan
    t, v = t[ok], v[ok] - np.mean(v[ok])
    band = 0.125 * (v.max() - v.min())
    if band <= 0:
        return math.nan
    side = np.where(v > band, 1, np.where(v < -band, -1, 0))  # the band's hysteresis: the last side left
    side[0] = side[0] or (1 if v[0] > 0 else -1)
    last = np.maximum.accumulate(np.where(side != 0, np.arange(side.size), 0))
    held = side[last]
    ups = t[1:][(held[1:] == 1) & (held[:-1] == -1)]
    return float(ups[-1] - ups[0]) / (ups.size - 1) * 1e-9 if ups.size >= 2 else math.nan


def _periods(cols: dict, starts: np.ndarray, ends: np.ndarray, period: np.ndarray, dt: float) -> np.ndarray:
    t, torque = cols["t_ns"], cols.get("surface_torque")
    if torque is None or not dt > 0:
        return np.full(starts.size, np.nan)
    return np.array(
        [_crossing_period(t[a:b], torque[a:b], p / dt) for a, b, p in zip(starts, ends, period, strict=True)]
    )


def _string_figures(geometry: Geometry | None, depth: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per window the string's first-mode period, gain sin(ωτ)/Z and cos(ωτ) at its depth (NaN without a geometry)."""
    if geometry is None:
        nan = np.full(depth.size, np.nan)
        return nan, nan, nan
    strings = [string_at(geometry, d) for d in depth]
    period = np.array([s.period_s for s in strings])
    gain = np.array([s.gain for s in strings])
    return period, gain, np.array([math.cos(2 * math.pi * s.travel_time_s / s.period_s) for s in strings])


def window_rows(
    cols: dict,
    idx: np.ndarray,
    states: np.ndarray,
    frame: tuple[int, int],
    geometry: Geometry | None,
    cfg: IndicatorConfig,
    source: str,
    sample_period: float = math.nan,
) -> IndicatorRows:
    """The rows of the windows the samples fall in (``idx``: each sample's window number, non-decreasing; ``frame``
    the first window's start and the window's length, ns; ``source`` as ``bottom_source``; ``sample_period`` the
    log's nominal interval [s])."""
    starts = np.flatnonzero(np.r_[True, np.diff(idx) > 0])
    ends = np.append(starts[1:], idx.size)
    nan = np.full(idx.size, np.nan)
    depth = _mean(cols["bit_depth"], starts) if cols.get("bit_depth") is not None else np.full(starts.size, np.nan)
    period, gain, ct = _string_figures(geometry, depth)
    tmax, tmin, t_ext = _extremes(cols, "surface_torque", starts)
    smax, smin, s_ext = _extremes(cols, "surface_speed", starts)
    tq = cols.get("surface_torque")
    tavg, savg = _mean(nan if tq is None else tq, starts), _mean(cols["surface_speed"], starts)
    dt = sample_period
    dT, low = _swing(tmax - tmin, t_ext, cfg.torque_average_s, period, cfg, dt)
    with np.errstate(invalid="ignore"):
        low |= frame[1] * 1e-9 < period  # a window shorter than a period may miss the swing
    dS, _ = _swing(smax - smin, s_ext, cfg.speed_average_s, period, cfg, dt)
    with np.errstate(invalid="ignore", divide="ignore"):
        tsi = (tmax - tmin) / np.abs(tavg)
        rpm = (smax - smin) / np.abs(savg)
        bit = np.maximum(gain * dT - ct * np.nan_to_num(dS), 0.0) / (2.0 * np.abs(savg))
    counted, tripping = _bottom(cols, states, starts, cfg, source)
    cls = np.where(bit >= cfg.severe_ssi, SEVERE, np.where(bit >= cfg.mild_ssi, MILD, NONE)).astype(np.int8)
    cls[~counted | ~np.isfinite(bit)] = UNCLASSIFIED
    t0, window_ns = frame
    win = idx[starts]
    return IndicatorRows(
        start_ns=t0 + win * window_ns,
        end_ns=t0 + (win + 1) * window_ns,
        samples=ends - starts,
        on_bottom=counted,
        depth_m=depth,
        period_s=period,
        tsi=tsi,
        rpm_spread=rpm,
        bit_ssi=bit,
        lower_bound=low & np.isfinite(bit),
        cls=cls,
        measured_ssi=_measured(cols, starts),
        mean_speed=savg,
        resolved_period_s=_periods(cols, starts, ends, period, sample_period),
        tripping=tripping,
    )


def _measured(cols: dict, starts: np.ndarray) -> np.ndarray:
    """The downhole tool's SSI per window, (max − min) / (2·mean) of its speed: from its peak-to-peak channel, else
    its MIN/MAX channels, else its samples (NaN without a downhole speed)."""
    mean_of = cols.get("bit_speed_measured")
    pp, hi, lo = cols.get("bit_speed_pp"), cols.get("bit_speed_max"), cols.get("bit_speed_min")
    with np.errstate(invalid="ignore", divide="ignore"):
        if pp is not None:
            swing = _reduce(np.fmax, pp, starts)
        elif hi is not None and lo is not None:
            swing = _reduce(np.fmax, hi, starts) - _reduce(np.fmin, lo, starts)
        elif mean_of is not None:
            swing = _reduce(np.fmax, mean_of, starts) - _reduce(np.fmin, mean_of, starts)
        else:
            return np.full(starts.size, np.nan)
        if mean_of is not None:
            mean = _mean(mean_of, starts)
        elif hi is not None and lo is not None:
            mean = _mean(0.5 * (hi + lo), starts)
        else:
            mean = _mean(cols["surface_speed"], starts)  # the bit's mean is the surface's over whole cycles
        return swing / (2.0 * np.abs(mean))
