"""Console output of an analysis (file adapter).

What a driller reads on the terminal: counts with the right singular or plural, speeds in
``--units`` (rad/s or rpm), times from the log start or UTC time of day for a log stamped in
wall-clock time; a number that is not known is shown as ``-``, never ``nan``.
"""

from __future__ import annotations

import math
import sys

from drillstring_observer.core.analysis import Summary
from drillstring_observer.io.units import SI, OutputUnits, is_wall_clock, iso_utc, time_of_day

SOURCES = {
    "estimate": "the estimated bit speed",
    "measured": "the measured bit speed",
    "none": "no bit speed (nothing to detect on)",
}


def plural(n: int, word: str, many: str | None = None) -> str:
    """``1 stick phase``, ``2 stick phases``, ``0 stick phases``."""
    return f"{n} {word if n == 1 else (many or word + 's')}"


def number(x: float | None, fmt: str = ".2f", unit: str = "") -> str:
    """A number for the console, ``-`` when it is not known (None or NaN)."""
    if x is None or not math.isfinite(x):
        return "-"
    return f"{x:{fmt}}{' ' + unit if unit else ''}"


def print_events(res, out=sys.stdout, t0: float = 0.0, units: OutputUnits = SI) -> None:
    """The events table: times from the log start, or UTC time of day in field units for a
    log stamped in wall-clock time."""
    ev = res.detection.events
    if not ev:
        short = too_short_line(res.summary)
        print(short or "  no stick-slip events", file=out)
        return
    wall = is_wall_clock(t0)
    tod = wall and units.field
    if wall and not tod:
        print(f"  times from the log start ({iso_utc(t0)}):", file=out)
    elif not wall:
        t0 = 0.0
    head = "time [UTC]" if tod else "time [s]"
    su, ks = units.speed_unit, units.speed_scale
    print(
        f"  {head:>10}  {'event':<6} {'severity':<8} {'SSI':>5} {'stuck':>6} {'period [s]':>10} "
        f"{f'bit speed min..max [{su}]':>27}  rig",
        file=out,
    )
    for e in ev:
        when = time_of_day(e.time) if tod else f"{e.time - t0:10.1f}"
        stuck = number(100 * e.stick_fraction, ".0f") + " %" if math.isfinite(e.stick_fraction) else "-"
        print(
            f"  {when:>10}  {e.kind:<6} {e.severity:<8} {number(e.ssi):>5} {stuck:>6} {number(e.period):>10} "
            f"{number(e.min_bit_speed * ks):>12} .. {number(e.max_bit_speed * ks):<6}  {e.state or '-'}",
            file=out,
        )


def rig_line(s: Summary) -> str | None:
    """Time in each rig state met, the stick-slip shares of the time drilling, the period with its spread and
    the long stops (None without rig states)."""
    rs, ss = s.rig_states, s.stick_slip
    if rs is None:
        return None
    times = ", ".join(f"{k} {v:.1f} s" for k, v in rs.time_by_state_s.items() if v > 0) or "no samples"
    shares = rs.stick_slip_share
    drilling = (
        f"; of the {rs.basis} time: severe {number(100 * shares['severe'], '.0f')} %, "
        f"mild {number(100 * shares['mild'], '.0f')} %"
        if shares.get("severe") is not None and shares.get("mild") is not None
        else ""
    )
    period = (
        f"; period {ss.median_period_s:.3g} s ({ss.period_p10_s:.3g}-{ss.period_p90_s:.3g})"
        if ss.median_period_s is not None and ss.period_p10_s is not None and ss.period_p90_s is not None
        else ""
    )
    stops = f", {plural(ss.long_stops, 'long stop')} ({ss.long_stop_time_s:.1f} s)" if ss.long_stops else ""
    return f"  rig: {times}{drilling}{period}{stops}"


def too_short_line(s: Summary) -> str | None:
    """What a log too short to classify showed (None when it was classified): no stick-slip
    period could be measured, so no severity is given, but the SSI, stuck share and stick
    phases seen are."""
    ss = s.stick_slip
    if not ss.too_short_to_classify:
        return None
    share = ss.stuck_share
    stuck = f"bit stuck {number(100 * share, '.0f')} % of the time" if share is not None else "stuck share -"
    return (
        f"  too short to classify: no stick-slip period could be measured in {s.duration_s:.1f} s "
        f"(no severity given); seen: SSI max {number(s.ssi.max)}, {stuck}, {plural(ss.stick_phases, 'stick phase')}"
    )


def _string(sm) -> str:
    """How the string was modelled, when a geometry was given: the wave relation with its travel time (without
    a geometry nothing: the summary's ``string_model`` says what the two-inertia model assumes)."""
    if sm is None or sm.travel_time_s is None:
        return ""
    return f", wave relation (τ {sm.travel_time_s:.2g} s)" if sm.kind == "wave" else ", lumped string"


def headline(res, log, units: OutputUnits = SI) -> str:
    """The first line of the console report."""
    s = res.summary
    obs = s.observer
    how = (
        f"observer {obs.design}, {obs.estimator.value} ({obs.variant.value}){_string(obs.string_model)}"
        if obs.estimated
        else f"no observer estimate: {obs.reason}"
    )
    rate = s.sample_rate_hz
    # a log sampled slower than 1 Hz (a rig export every 3 s) is "every 3 s", never "at 0 Hz"
    at = (f" at {rate:.0f} Hz" if rate >= 1.0 else f" every {1.0 / rate:.3g} s") if rate else ""
    phases = plural(s.stick_slip.stick_phases, "stick phase")
    src = s.detector_input.value
    return f"{log}: {s.duration_s:.1f} s{at}, {how}; {phases}, detector on {SOURCES.get(src, src)}"


def estimation_line(s: Summary, units: OutputUnits = SI) -> str | None:
    """The estimation error against the log's truth, if it has one."""
    e = s.estimation_error
    if e is None:
        return None
    ks, kt = units.speed_scale, units.torque_scale
    bit = number(e.bit_speed_rms * ks if e.bit_speed_rms is not None else None, ".3f", units.speed_unit)
    tob_rms = e.torque_on_bit_rms * kt if e.torque_on_bit_rms is not None else None
    # N·m to the unit on a field string (hundreds), three digits on a lab rig's (a fraction of a N·m)
    small = tob_rms is not None and abs(tob_rms) < 100.0
    tob = number(tob_rms, ".2f" if units.field else (".3g" if small else ".0f"), units.torque_unit)
    return f"  estimation error vs truth (after {e.after_s:g} s): bit speed {bit} RMS, torque-on-bit {tob} RMS"


def credibility_warning(s: Summary) -> str | None:
    """The WARNING line of an estimate its innovations show is not credible (None otherwise)."""
    if s.credibility is None or s.credibility.credible is not False:
        return None
    return (
        f"WARNING: {s.credibility.reason}; the bit-speed estimate of observer {s.observer.design} and the stick-slip "
        "figures from it are not to be trusted (a design that amplifies the sensor noise, or a log that does not fit "
        "the rig parameters)"
    )


def indicator_lines(s: Summary) -> list[str]:
    """The surface indicators in a few lines: the window and what counted, the class shares and figures, and one
    line for each figure that could not be computed (none without indicators)."""
    ind = s.indicators
    if ind is None:
        return []
    out = []
    if ind.windows:
        basis = {"wob": "on bottom (WOB)", "depth": "on bottom (bit at hole depth)", "rotating": "rotating"}
        sh = ind.share_by_class
        classes = (
            f"; bit stopping {100 * sh['severe']:.0f} %, mild {100 * sh['mild']:.0f} %, none {100 * sh['none']:.0f} %"
            if sh.get("severe") is not None and sh.get("mild") is not None and sh.get("none") is not None
            else ""
        )
        figures = f"; torque spread median {number(ind.tsi_median, '.2f')}"
        if ind.bit_ssi_p90 is not None:
            figures += f", bit SSI from the surface torque p90 {ind.bit_ssi_p90:.2f}"
        low = f" ({ind.lower_bound_windows} windows a lower bound)" if ind.lower_bound_windows else ""
        low += f"; {plural(ind.tripping_windows, 'window')} tripping, not counted" if ind.tripping_windows else ""
        out.append(
            f"  surface indicators: window {ind.window_s:.3g} s, {ind.counted_time_s:.0f} s "
            f"{basis.get(ind.on_bottom_from, ind.on_bottom_from)}{classes}{figures}{low}"
        )
        if ind.episodes:
            out.append(f"  surface indicators: {plural(len(ind.episodes), 'episode')} (indicator_events.csv)")
        out += _depth_lines(ind.depth_ranges)
    out += [f"  surface indicators: {why}" for why in ind.cannot]
    return out


def _depth_lines(ranges, most: int = 4) -> list[str]:
    """The string's parameters used over each depth range (the first ``most``; the rest in summary.json)."""
    out = []
    for r in ranges[:most]:
        where = "no bit depth" if math.isnan(r.from_m) else f"bit at {r.from_m:.0f}-{r.to_m:.0f} m"
        out.append(
            f"  string, {where}: k {r.stiffness:.4g} N·m/rad, Jb {r.bha_inertia:.4g} kg·m², first mode "
            f"{r.period_s:.3g} s, τ {r.travel_time_s:.3g} s, Z {r.impedance:.4g} N·m·s/rad "
            f"({plural(r.windows, 'window')})"
        )
    if len(ranges) > most:
        out.append(
            f"  string: {len(ranges) - most} more depth ranges in summary.json (surface_indicators.depth_ranges)"
        )
    return out
