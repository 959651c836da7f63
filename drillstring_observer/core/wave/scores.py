"""How a bit-speed estimate compares with the true one (simulated logs): the figures of issue 23.

* ``rms_pct``: RMS of the bit-speed error after ``settle`` s, as % of the mean surface speed (where both are finite);
* stick phases as the product finds them: the detector (``BatchDetector``, default settings) run on the estimate
  and on the true bit speed. ``recall``: the share of the true phases (those that begin after ``settle``) that a
  phase found on the estimate overlaps (neither counting those within the detector's shortest stop of the
  estimate's ends: offline the last τ of a log has no estimate); ``false_share``: the share of the phases found
  on the estimate that overlap no true one and where the true bit never turns slower than the detector's stop
  threshold (5 % of the mean surface speed): a stop the bit never made. ``sample_recall`` / ``sample_false``:
  the same per sample (marked stuck where the bit is stuck; marked stuck where the true bit turns faster than
  the detector's exit threshold, 15 % of the mean surface speed);
* ``ssi_err_pct``: the mean SSI of the detector's classified windows (period known, after ``settle``) on the
  estimate against the one on the true bit speed, in % of the latter; ``period`` the detector's on the true bit.
"""

from __future__ import annotations

import numpy as np

from drillstring_observer.core.detection import BatchDetector, DetectorConfig


def detect(t: np.ndarray, bit: np.ndarray, surface: np.ndarray, settle: float):
    """(stuck per sample, stick phases that begin after ``settle``, mean classified-window SSI, median period) of the
    detector (t in s)."""
    det = BatchDetector(DetectorConfig())
    stuck = det.feed(np.round(t * 1e9).astype(np.int64), bit, surface)
    res = det.finish()
    t0 = t[0] + settle
    ssi = [s.ssi for s in res.stats if np.isfinite(s.ssi) and np.isfinite(s.period) and s.time >= t0]
    phases = [(a, b) for a, b in res.phases if a >= t0]
    periods = [s.period for s in res.stats if np.isfinite(s.period)]
    return stuck, phases, float(np.mean(ssi)) if ssi else float("nan"), float(np.median(periods)) if periods else 0.0


def overlapped(phases, others) -> np.ndarray:
    """Per phase (start, end) of ``phases``: whether any of ``others`` overlaps it."""
    return np.array([any(a < d and c < b for c, d in others) for a, b in phases], dtype=bool)


def scores(t, bit_true, stuck_true, surface, bit_est, settle: float = 5.0) -> dict:
    """The figures (module docstring) of ``bit_est`` against the truth; arrays (N,), t in s."""
    m = (t >= t[0] + settle) & np.isfinite(bit_est)
    mean = float(np.mean(np.abs(surface[m])))
    err = bit_est[m] - bit_true[m]
    est_stuck, est_phases, ssi_est, _ = detect(t, bit_est, surface, settle)
    _, true_phases, ssi_true, period = detect(t, bit_true, surface, settle)
    lo, hi = t[m][0], t[m][-1]  # phases where the estimate exists, long enough there for the detector to confirm
    short = (DetectorConfig().min_stick_periods + DetectorConfig().median_periods) * period
    true_phases = [(a, b) for a, b in true_phases if b > lo + short and a < hi - short]
    est_phases = [(a, b) for a, b in est_phases if b > lo + short and a < hi - short]
    marked, truly = est_stuck[m], stuck_true[m]
    moving = bit_true[m] > DetectorConfig().exit_fraction * mean
    found = overlapped(true_phases, est_phases)
    slow = DetectorConfig().enter_fraction * mean  # a phase over a bit this slow is a stop, found or not
    real = overlapped(est_phases, true_phases) | np.array(
        [bool(np.min(bit_true[(t >= a) & (t <= b)], initial=np.inf) < slow) for a, b in est_phases], dtype=bool
    )
    return {
        "rms": float(np.sqrt(np.mean(err**2))),
        "rms_pct": 100.0 * float(np.sqrt(np.mean(err**2))) / mean,
        "phases": len(true_phases),
        "recall": float(found.mean()) if found.size else float("nan"),
        "false_share": float(1.0 - real.mean()) if real.size else 0.0,
        "sample_recall": float(np.mean(marked[truly])) if truly.any() else float("nan"),
        "sample_false": float(np.mean(moving[marked])) if marked.any() else 0.0,
        "ssi_true": ssi_true,
        "ssi_est": ssi_est,
        "ssi_err_pct": 100.0 * abs(ssi_est - ssi_true) / ssi_true if ssi_true > 0 else float("nan"),
        "stuck_share": float(np.mean(truly)),
        "period": period if period > 0 else float("nan"),
    }
