"""report.png: the figure a driller reads, on any log length (file adapter).

Panels, top to bottom: the overview of the whole log (SSI and stuck share from the
detector's window statistics over the severity bands, events numbered), the speeds over
the whole log (min/max bands of a long log, lines of a short one), the operating inputs,
and the worst stretch zoomed in with the raw speeds and torques-on-bit. The events are
listed one a line beside the panels. Time is seconds from the log start, or UTC time of
day for a log stamped in wall-clock time. y-limits come from robust percentiles of what is
drawn, so one spike does not flatten a panel; input samples the observer skipped are not
drawn. Speeds in rad/s or rpm (``--units``), torques in kN·m.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from drillstring_observer.core.analysis import AnalysisResult
from drillstring_observer.io.outputs.figure_indicators import draw_indicator_overview, draw_worst_hour, indicator_top
from drillstring_observer.io.outputs.figure_parts import headline_text, legend, state_band, wob_axis
from drillstring_observer.io.outputs.files import cannot_write
from drillstring_observer.io.outputs.plot_data import Plot, spans
from drillstring_observer.io.units import SI, OutputUnits, is_wall_clock, time_of_day

SEVERITY_COLORS = {"severe": "tab:red", "mild": "tab:orange", "none": "tab:green"}
SSI_BANDS = ((0.0, 0.5, "none"), (0.5, 1.0, "mild"), (1.0, math.inf, "severe"))  # SSI bands of the overview
MAX_LISTED = 28  # events listed beside the panels (the rest are in events.csv)
MAX_SHADED = 150  # stick phases shaded on the whole-log speeds (more would be stripes)
LABEL_LEVELS = 4  # rows of event numbers on the overview
KNM = 1e-3  # the figure's torques in kN·m
STYLE = {
    "surface": dict(color="0.35", label="surface speed"),
    "bit_est": dict(color="tab:blue", label="bit speed (estimate)"),
    "bit_true": dict(color="tab:green", label="bit speed (true)"),
    "bit_measured": dict(color="tab:purple", label="bit speed (measured)"),
    "tob_est": dict(color="tab:blue", label="torque-on-bit (estimate)"),
    "tob_true": dict(color="tab:green", label="torque-on-bit (true)"),
    "tob_measured": dict(color="tab:purple", label="torque-on-bit (measured)"),
    "surface_torque": dict(color="0.35", label="surface torque"),
}


def robust_limits(
    arrays, include_zero: bool = False, q: float = 0.2, margin: float = 0.1
) -> tuple[float, float] | None:
    """y-limits from the ``q`` and ``100 - q`` percentiles of the finite values, widened by
    ``margin`` of the range: a few spikes do not set the scale."""
    parts = [np.asarray(a, dtype=float).ravel() for a in arrays if a is not None]
    v = np.concatenate(parts) if parts else np.zeros(0)
    v = v[np.isfinite(v)]
    if not v.size:
        return None
    lo, hi = np.percentile(v, [q, 100.0 - q])
    if include_zero:
        lo, hi = min(lo, 0.0), max(hi, 0.0)
    pad = (hi - lo) * margin or max(abs(hi) * 0.1, 1e-3)
    return float(lo - pad), float(hi + pad)


class TimeAxis:
    """Absolute times [s] to the x axis: seconds from the log start, or matplotlib dates
    (UTC time of day) for a wall-clock log."""

    def __init__(self, t0: float) -> None:
        import matplotlib.dates as mdates

        self.t0 = t0
        self.wall = is_wall_clock(t0)
        self.epoch = float(mdates.date2num(np.datetime64("1970-01-01T00:00:00"))) if self.wall else 0.0

    def x(self, t):
        t = np.asarray(t, dtype=float)
        return t / 86400.0 + self.epoch if self.wall else t - self.t0

    def width(self, dt):
        return np.asarray(dt, dtype=float) / 86400.0 if self.wall else np.asarray(dt, dtype=float)

    def style(self, ax) -> None:
        if self.wall:
            import datetime

            import matplotlib.dates as mdates

            loc = mdates.AutoDateLocator(tz=datetime.UTC, minticks=4, maxticks=10)
            ax.xaxis.set_major_locator(loc)
            ax.xaxis.set_major_formatter(mdates.ConciseDateFormatter(loc, tz=datetime.UTC))
            ax.set_xlabel("time of day [UTC]")
        else:
            ax.set_xlabel("time from the log start [s]")

    def label(self, t: float) -> str:
        return time_of_day(t) if self.wall else f"{t - self.t0:.1f} s"


def _curve(ax, tx: TimeAxis, env, scale: float, **style) -> list:
    """One whole-log curve: a line when raw, a min/max band when reduced; the drawn values."""
    t, lo, hi = env.bands()
    if not t.size:
        return []
    if env.raw:
        ax.plot(tx.x(t), lo * scale, lw=1.0, **style)
        return [lo * scale]
    ax.fill_between(tx.x(t), lo * scale, hi * scale, alpha=0.45, lw=0.8, **style)  # an edge: a flat band stays visible
    return [lo * scale, hi * scale]


def _limits(ax, drawn, include_zero: bool = False) -> None:
    lim = robust_limits(drawn, include_zero)
    if lim is not None:
        ax.set_ylim(*lim)


def _stats(plot: Plot) -> dict[str, np.ndarray]:
    if plot.stats is None:
        return {
            k: np.zeros(0) for k in ("t", "t0", "t1", "ssi", "ssi_lo", "ssi_hi", "sf", "bmin", "bmax", "bmean", "smean")
        }
    return plot.stats.series()


def _overview(ax, tx: TimeAxis, plot: Plot, res: AnalysisResult) -> None:
    s = _stats(plot)
    finite = s["ssi"][np.isfinite(s["ssi"])]
    top = max(1.4, 1.2 * float(np.percentile(finite, 95))) if finite.size else indicator_top(res)  # wind-up off scale
    for a, b, name in SSI_BANDS:
        ax.axhspan(a, min(b, top), color=SEVERITY_COLORS[name], alpha=0.10, lw=0)
        ax.text(
            0.998,
            (a + min(b, top)) / 2,
            name,
            transform=ax.get_yaxis_transform(),
            fontsize=7,
            va="center",
            ha="right",
            color=SEVERITY_COLORS[name],
        )
    if s["t"].size:
        x = tx.x(s["t"])
        ax.fill_between(x, s["ssi_lo"], s["ssi_hi"], color="k", alpha=0.15, lw=0)
        ax.plot(x, s["ssi"], color="k", lw=1.2, label="SSI (window)")
        ax2 = ax.twinx()
        ax2.plot(x, 100.0 * s["sf"], color="tab:red", lw=1.0, label="stuck share")
        ax2.set_ylim(0, 105)
        ax2.set_ylabel("stuck share [%]", color="tab:red")
        ax.plot([], [], color="tab:red", lw=1.0, label="stuck share [%] (right)")
    elif not draw_indicator_overview(ax, tx, res, top):
        ax.text(0.5, 0.5, "no detector windows (log too short, or no bit speed)", transform=ax.transAxes, ha="center")
    a, b = plot.zoom.span
    if math.isfinite(a):
        ax.axvspan(tx.x(a), tx.x(b), color="tab:blue", alpha=0.12, lw=0)
        ax.text(tx.x(b), top * 0.97, "zoom ", ha="right", va="top", fontsize=7, color="tab:blue")
    ax.set_ylim(0, top)
    ax.set_ylabel("SSI")
    state_band(ax, tx, plot.states, plot.t1)
    legend(ax, loc="upper left", fontsize=7, ncol=3)
    _event_marks(ax, tx, res, top)


def _event_marks(ax, tx: TimeAxis, res: AnalysisResult, top: float) -> None:
    """Each event a vertical line; the listed ones numbered, on the first free row, so no
    two numbers collide."""
    events = res.detection.events
    if not events:
        return
    xs = tx.x([e.time for e in events])
    ax.vlines(xs, 0, top, colors=[SEVERITY_COLORS.get(e.severity, "k") for e in events], lw=0.8, ls=":")
    lo, hi = ax.get_xlim() if len(events) == 1 else (float(xs.min()), float(xs.max()))
    gap = 0.025 * max(hi - lo, tx.width(1.0))
    last = [-math.inf] * LABEL_LEVELS
    for k, (e, x) in enumerate(zip(events[:MAX_LISTED], xs)):
        level = next((j for j in range(LABEL_LEVELS) if x - last[j] >= gap), None)
        if level is None:
            continue
        last[level] = x
        ax.text(
            x,
            top * (0.90 - 0.09 * level),
            f"{k + 1}",
            fontsize=7,
            ha="center",
            va="center",
            color="k",
            bbox=dict(boxstyle="round,pad=0.15", fc="white", ec=SEVERITY_COLORS.get(e.severity, "k"), lw=0.8),
        )


def _event_table(fig, tx: TimeAxis, res: AnalysisResult, rect) -> None:
    events = res.detection.events
    lines = ["events", ""]
    if not events:
        short = res.summary.stick_slip.too_short_to_classify
        lines.append("too short to classify (no stick-slip period measured)" if short else "no stick-slip events")
    for k, e in enumerate(events[:MAX_LISTED]):
        stuck = f"{100 * e.stick_fraction:3.0f}%" if math.isfinite(e.stick_fraction) else "   -"
        lines.append(f"{k + 1:>2} {tx.label(e.time):>10} {e.kind:<6} {e.severity:<6} SSI {e.ssi:4.2f} stuck {stuck}")
    if len(events) > MAX_LISTED:
        lines.append(f"... {len(events) - MAX_LISTED} more in events.csv")
    fig.text(rect[0], rect[1], "\n".join(lines), family="monospace", fontsize=7, va="top", ha="left")


def _speeds(ax, tx: TimeAxis, plot: Plot, units: OutputUnits, source: str) -> None:
    """A short log's speeds as lines; a long log's from the detector's windows (each spans
    several periods: min..max band and means, no false beating of bucket against cycle)."""
    raw = all(e.raw for e in plot.series.values())
    s = _stats(plot)
    k = units.speed_scale
    drawn = []
    if raw or not s["t"].size:
        for name in ("surface", "bit_true", "bit_measured", "bit_est"):
            if name in plot.series:
                drawn += _curve(ax, tx, plot.series[name], k, **STYLE[name])
        title = "speeds over the whole log"
    else:
        x = tx.x(s["t"])
        which = {"estimate": "estimate", "measured": "measured"}.get(source, source)
        ax.fill_between(
            x,
            s["bmin"] * k,
            s["bmax"] * k,
            color="tab:blue",
            alpha=0.25,
            lw=0.5,
            label=f"bit speed ({which}): lowest..highest in the window",
        )
        ax.plot(x, s["bmean"] * k, color="tab:blue", lw=1.2, label=f"bit speed ({which}): window mean")
        ax.plot(x, s["smean"] * k, color="0.35", lw=1.2, label="surface speed: window mean")
        drawn = [s["bmin"] * k, s["bmax"] * k, s["smean"] * k]
        title = "speeds over the whole log, from the detector's windows (the raw curves: zoom below)"
    _limits(ax, drawn, include_zero=True)
    ax.set_ylabel(f"speed [{units.speed_unit}]")
    ax.set_title(title, fontsize=9, loc="left", y=1.0)
    legend(ax, loc="upper right", fontsize=7, ncol=2)


def _inputs(ax, tx: TimeAxis, plot: Plot, units: OutputUnits) -> None:
    drawn = []
    if "surface" in plot.series:
        drawn = _curve(ax, tx, plot.series["surface"], units.speed_scale, **STYLE["surface"])
    _limits(ax, drawn, include_zero=True)
    ax.set_ylabel(f"surface speed\n[{units.speed_unit}]")
    right = "voltage" if "voltage" in plot.series else ("surface_torque" if "surface_torque" in plot.series else None)
    if right is not None:
        ax2 = ax.twinx()
        scale, label = (1.0, "motor voltage [V]") if right == "voltage" else (KNM, "surface torque [kN·m]")
        d2 = _curve(ax2, tx, plot.series[right], scale, color="tab:brown", label=label)
        _limits(ax2, d2, include_zero=right == "voltage")
        ax2.set_ylabel(label, color="tab:brown")
    wob_axis(ax, tx, plot, _curve)
    ax.set_title(
        "operating inputs" + (f": surface speed and {label.split(' [')[0]}" if right else ": surface speed"),
        fontsize=9,
        loc="left",
        y=1.0,
    )


def _zoom(axs, tx: TimeAxis, plot: Plot, res: AnalysisResult, units: OutputUnits) -> None:
    z = plot.zoom
    ax_w, ax_t = axs
    if not z.best or not z.best["t"].size:
        ax_w.text(0.5, 0.5, "no samples", transform=ax_w.transAxes, ha="center")
        return
    x = tx.x(z.best["t"])
    drawn_w, drawn_t = [], []
    for name in ("surface", "bit_true", "bit_measured", "bit_est"):
        if name in z.best:
            y = z.best[name] * units.speed_scale
            ax_w.plot(x, y, lw=1.4 if name == "bit_true" else 1.0, ls="--" if name == "bit_est" else "-", **STYLE[name])
            drawn_w.append(y)
    for name in ("tob_true", "tob_measured", "tob_est"):
        if name in z.best:
            y = z.best[name] * KNM
            ax_t.plot(x, y, lw=1.4 if name == "tob_true" else 1.0, ls="--" if name == "tob_est" else "-", **STYLE[name])
            drawn_t.append(y)
    _limits(ax_w, drawn_w, include_zero=True)
    _limits(ax_t, drawn_t)
    a, b = z.span
    ph = [(p, q - p) for p, q in res.detection.phases if q >= a and p <= b]
    for ax in axs:
        ax.broken_barh(
            [(tx.x(p), tx.width(w)) for p, w in ph],
            (0, 1),
            transform=ax.get_xaxis_transform(),
            color="tab:red",
            alpha=0.12,
            lw=0,
        )
        ax.set_xlim(tx.x(a), tx.x(b))
    st = z.stat
    what = (
        f"window of highest SSI ({st.ssi:.2f}, stuck {100 * st.stick_fraction:.0f} %, ending {tx.label(st.time)})"
        if st is not None
        else "the log's start"
    )
    ax_w.set_title(f"zoom on the worst stretch: {what}; shaded: stick phases", fontsize=9, loc="left", y=1.0)
    ax_w.set_ylabel(f"speed [{units.speed_unit}]")
    ax_t.set_ylabel("torque-on-bit [kN·m]")
    legend(ax_w, loc="upper right", fontsize=7, ncol=2)
    legend(ax_t, loc="upper right", fontsize=7)


def _panels(fig):
    """The report's panels: overview, speeds, inputs, and the zoom's speeds and torque-on-bit."""
    gs = fig.add_gridspec(
        6,
        2,
        width_ratios=(4.0, 1.15),
        height_ratios=(1.3, 1.1, 0.75, 0.12, 1.3, 1.0),
        hspace=0.35,
        wspace=0.12,
        left=0.06,
        right=0.98,
        top=0.95,
        bottom=0.05,
    )
    ax_o = fig.add_subplot(gs[0, 0])
    ax_s = fig.add_subplot(gs[1, 0], sharex=ax_o)
    ax_i = fig.add_subplot(gs[2, 0], sharex=ax_o)
    ax_w = fig.add_subplot(gs[4, 0])
    ax_t = fig.add_subplot(gs[5, 0], sharex=ax_w)
    return ax_o, ax_s, ax_i, ax_w, ax_t


def draw_report(
    plot: Plot, res: AnalysisResult, path: Path, title: str = "", units: OutputUnits = SI
) -> dict[str, tuple[float, float]]:
    """report.png from the gathered ``Plot`` (see the module docstring); returns the y-limits
    of the speed panels (``speeds``, ``zoom_speeds``, in the shown unit) and of the
    zoomed torque-on-bit (``zoom_torque`` [kN·m])."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plot.add_stats(res.detection.stats if res.signals is None else [])
    tx = TimeAxis(plot.t0 if plot.t0 is not None else 0.0)
    fig = plt.figure(figsize=(15, 13))
    ax_o, ax_s, ax_i, ax_w, ax_t = _panels(fig)
    _overview(ax_o, tx, plot, res)
    _speeds(ax_s, tx, plot, units, res.detector_input.value)
    _inputs(ax_i, tx, plot, units)
    _zoom((ax_w, ax_t), tx, plot, res, units)
    _ = res.summary.observer.estimated or draw_worst_hour(ax_w, tx, res)  # a slow log: the indicators' worst hour
    if plot.t0 is not None and plot.t1 > plot.t0:
        ax_o.set_xlim(tx.x(plot.t0), tx.x(plot.t1))
    duration = plot.t1 - plot.t0 if plot.t0 is not None else 0.0
    # stick phases shaded where they can be told apart (the overview's stuck share says the rest)
    phases = res.detection.phases if len(res.detection.phases) <= MAX_SHADED else []
    sp = [(tx.x(a), tx.width(b - a)) for a, b in spans(phases, duration)]
    ax_s.broken_barh(sp, (0, 1), transform=ax_s.get_xaxis_transform(), color="tab:red", alpha=0.10, lw=0)
    for ax in (ax_o, ax_s, ax_i, ax_w, ax_t):
        ax.grid(alpha=0.3)
        tx.style(ax)
    for ax in (ax_o, ax_s, ax_w):
        ax.tick_params(labelbottom=False)
        ax.set_xlabel("")
    ax_o.set_title(
        "overview: stick-slip severity index over the whole log (bands: SSI < 0.5 none, 0.5-1 mild, >= 1 severe)",
        fontsize=9,
        loc="left",
        y=1.0,
    )
    if not res.summary.observer.estimated and not ax_t.lines:  # a measured torque-on-bit is drawn instead
        ax_t.text(
            0.5,
            0.5,
            "no observer estimate:\n" + res.summary.observer.reason,
            transform=ax_t.transAxes,
            ha="center",
            va="center",
            fontsize=9,
            wrap=True,
        )
    _event_table(fig, tx, res, (0.80, 0.95))
    fig.suptitle(headline_text(res, title), fontsize=11, x=0.06, ha="left")
    limits = {"speeds": ax_s.get_ylim(), "zoom_speeds": ax_w.get_ylim(), "zoom_torque": ax_t.get_ylim()}
    try:
        fig.savefig(path, dpi=90)
    except OSError as err:
        raise cannot_write(path, err) from None
    finally:
        plt.close(fig)
    return limits
