"""summary.json: the analysis in numbers, rounded to what they mean (file adapter).

Numbers keep 6 significant digits; times (keys ending in ``_s``) are kept to the
millisecond, so an epoch start keeps its milliseconds and a duration reads ``60.0``, not
``60.00000000000001``. A log stamped in wall-clock time also gets ``start_time_utc``
(ISO 8601). Units stay SI whatever ``--units`` says: the file is for programs.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict
from pathlib import Path

from drillstring_observer.core.analysis import AnalysisResult, ObserverSummary, Summary
from drillstring_observer.core.lowrate import IndicatorSummary
from drillstring_observer.io.outputs.files import cannot_write
from drillstring_observer.io.units import is_wall_clock, iso_utc

DIGITS = 6  # significant digits of a number
TIME_DECIMALS = 3  # a time [s] to the millisecond


def round_number(x: float, time: bool = False) -> float | None:
    """One number as summary.json keeps it (None for NaN or inf)."""
    if not math.isfinite(x):
        return None
    if time and abs(x) >= 1.0:
        return round(x, TIME_DECIMALS)
    return float(f"{x:.{DIGITS}g}")


def rounded(obj, time: bool = False):
    """A JSON-ready copy of ``obj`` with every float rounded; a key ending in ``_s`` (or
    anything under one, such as ``timing_s``) holds times."""
    if isinstance(obj, dict):
        return {k: rounded(v, time or (isinstance(k, str) and k.endswith("_s"))) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [rounded(v, time) for v in obj]
    if isinstance(obj, bool) or obj is None or isinstance(obj, (int, str)):
        return obj
    if isinstance(obj, float) or hasattr(obj, "__float__"):
        return round_number(float(obj), time)
    return obj


def observer_dict(obs: ObserverSummary) -> dict:
    if not obs.estimated:
        return {"estimated": False, "reason": obs.reason}
    out = {
        "estimated": True,
        "design": obs.design,
        "estimator": obs.estimator.value if obs.estimator is not None else None,
        "variant": obs.variant.value if obs.variant is not None else None,
        "samples_used": obs.samples_used,
        "samples_skipped": dict(obs.samples_skipped),
        "resets": dict(obs.resets),
    }
    if obs.estimator is not None and obs.estimator.stick_aware:
        out["stick_share"] = obs.stick_share
    if obs.string_model is not None:
        out["string_model"] = asdict(obs.string_model)
    return out


def indicators_dict(ind: IndicatorSummary, t0: float) -> dict:
    """The surface indicators (``core.lowrate``); episode times in seconds from the log's start."""
    out = asdict(ind)
    out["episodes"] = [
        {
            "start_s": e.start_ns * 1e-9 - t0,
            "end_s": e.end_ns * 1e-9 - t0,
            "severity": e.severity,
            "max_bit_ssi": e.max_bit_ssi,
            "depth_m": e.depth_m,
        }
        for e in ind.episodes
    ]
    return out


def summary_dict(s: Summary) -> dict:
    """The summary in summary.json's shape (not yet rounded): the one place it is laid out."""
    out: dict = {
        "start_time_s": s.start_time_s,
        "duration_s": s.duration_s,
        "samples": s.samples,
        "sample_rate_hz": s.sample_rate_hz,
        "observer": observer_dict(s.observer),
    }
    if s.credibility is not None:
        v = s.credibility.values()
        out["estimate_credible"] = v["estimate_credible"]
        out["credibility"] = {"reason": v["credibility_reason"], **v["innovations"]}
    out["detector_input"] = s.detector_input.value
    out["stick_slip"] = asdict(s.stick_slip)
    out["ssi"] = asdict(s.ssi)
    if s.rig_states is not None:
        out["rig_states"] = asdict(s.rig_states)
    if s.estimation_error is not None:
        out["estimation_error"] = asdict(s.estimation_error)
    if s.indicators is not None:
        out["surface_indicators"] = indicators_dict(s.indicators, s.start_time_s)
    out["timing_s"] = dict(s.timing_s)
    if s.source is not None:
        src = s.source
        out["source"] = {"log": src.log, "messages": src.messages, "skipped_messages": src.skipped_messages}
    if s.warnings is not None:
        out["warnings"] = list(s.warnings)
    if s.source is not None:
        if src.skipped_rows:
            out["source"]["skipped_rows"] = dict(src.skipped_rows)
        if src.late_samples:
            out["source"]["late_samples"] = src.late_samples
        if src.salvaged is not None:
            out["source"]["salvaged"] = src.salvaged
    return out


def summary_document(res: AnalysisResult) -> dict:
    """The summary as written: rounded, with the wall-clock start when there is one."""
    s = summary_dict(res.summary)
    t0 = s.get("start_time_s")
    if is_wall_clock(t0):
        items = list(s.items())
        at = [k for k, _ in items].index("start_time_s") + 1
        s = dict(items[:at] + [("start_time_utc", iso_utc(t0))] + items[at:])
    return rounded(s)


def write_summary(res: AnalysisResult, path: Path) -> None:
    try:
        path.write_text(json.dumps(summary_document(res), indent=2, allow_nan=False) + "\n")
    except OSError as err:
        raise cannot_write(path, err) from None
