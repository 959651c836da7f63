"""Writing analysis results: CSV, JSON and the report figure (file adapter)."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np

from drillstring_sim.errors import BagError

from .analysis import AnalysisResult


def _f(x: float) -> str:
    return "" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.6g}"


def _t(x: float) -> str:
    """A time in s: fixed decimals, so epoch stamps of field logs keep their milliseconds."""
    return "" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.3f}"


def write_estimates_csv(res: AnalysisResult, path: Path) -> None:
    sig = res.signals
    cols = {"time_s": sig.t, "surface_speed": sig.surface_speed}
    nan = np.full(sig.t.size, np.nan)
    cols["bit_speed_est"] = res.bit_speed_est if res.z is not None else nan
    cols["torque_on_bit_est"] = res.torque_on_bit_est if res.z is not None else nan
    if sig.bit_speed_true is not None:
        cols["bit_speed_true"] = sig.bit_speed_true
        cols["torque_on_bit_true"] = sig.torque_on_bit_true if sig.torque_on_bit_true is not None else nan
    if sig.bit_speed_measured is not None:
        cols["bit_speed_measured"] = sig.bit_speed_measured
    fmt = ["%.6f"] + ["%.9g"] * (len(cols) - 1)
    with open(path, "w", newline="") as fh:
        fh.write(",".join(cols) + "\n")
        for lo in range(0, sig.t.size, 100_000):  # in blocks: bounded memory on day-long logs
            block = np.column_stack([np.asarray(c[lo : lo + 100_000], dtype=float) for c in cols.values()])
            np.savetxt(fh, block, delimiter=",", fmt=fmt)


def write_events_csv(res: AnalysisResult, path: Path) -> None:
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["time_s", "kind", "severity", "ssi", "period_s", "min_bit_speed", "max_bit_speed"])
        for e in res.detection.events:
            w.writerow([_t(e.time), e.kind, e.severity, _f(e.ssi), _f(e.period), _f(e.min_bit_speed), _f(e.max_bit_speed)])


def write_phases_csv(res: AnalysisResult, path: Path) -> None:
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["start_s", "end_s"])
        for a, b in res.detection.phases:
            w.writerow([_t(a), _t(b)])


def write_summary(res: AnalysisResult, path: Path) -> None:
    path.write_text(json.dumps(res.summary, indent=2, allow_nan=False) + "\n")


PLOT_BUCKETS = 2000  # a long log is drawn as its min/max envelope over this many time buckets


def envelope(t: np.ndarray, y: np.ndarray, buckets: int = PLOT_BUCKETS) -> tuple[np.ndarray, np.ndarray]:
    """(t, y) reduced to the min and max of each of ``buckets`` equal runs of samples: at a
    figure's resolution the same picture (every stop and every peak stays), at a fraction of
    the memory; short series are returned as they are."""
    if t.size <= 10 * buckets:
        return t, y
    edges = np.unique(np.linspace(0, t.size, buckets + 1).astype(np.int64))[:-1]
    mid = edges + np.diff(np.append(edges, t.size)) // 2
    lo, hi = np.fmin.reduceat(y, edges), np.fmax.reduceat(y, edges)
    return np.column_stack([t[edges], t[mid]]).ravel(), np.column_stack([lo, hi]).ravel()


def _spans(phases: list[tuple[float, float]], duration: float, buckets: int = PLOT_BUCKETS) -> list[tuple[float, float]]:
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


def write_report_png(res: AnalysisResult, path: Path, title: str = "") -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sig = res.signals
    t = sig.t

    def plot(ax, y, **kw):
        ax.plot(*envelope(t, y), **kw)

    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(12, 7), sharex=True)
    plot(ax1, sig.surface_speed, color="0.3", lw=1.0, label="surface speed Ωt")
    if sig.bit_speed_true is not None:
        plot(ax1, sig.bit_speed_true, color="tab:green", lw=1.2, label="bit speed (true)")
    if sig.bit_speed_measured is not None:
        plot(ax1, sig.bit_speed_measured, color="tab:purple", lw=1.0, label="bit speed (measured)")
    if res.z is not None:
        plot(ax1, res.bit_speed_est, color="tab:blue", lw=1.0, ls="--", label=f"bit speed (estimate, {res.summary['observer'].get('design', '')})")
        plot(ax2, res.torque_on_bit_est / 1e3, color="tab:blue", lw=1.0, ls="--", label="torque-on-bit (estimate)")
    if sig.torque_on_bit_true is not None:
        plot(ax2, sig.torque_on_bit_true / 1e3, color="tab:green", lw=1.2, label="torque-on-bit (true)")
    duration = float(t[-1] - t[0]) if t.size else 0.0
    for ax in (ax1, ax2):
        for a, b in _spans(res.detection.phases, duration):
            ax.axvspan(a, b, color="tab:red", alpha=0.12, lw=0)
    colors = {"severe": "tab:red", "mild": "tab:orange", "none": "tab:green"}
    for e in res.detection.events:
        ax1.axvline(e.time, color=colors[e.severity], lw=1.5, ls=":")
        ax1.annotate(f"{e.kind}: {e.severity}\nSSI {e.ssi:.2f}", (e.time, 1.0), xycoords=("data", "axes fraction"),
                     fontsize=8, va="top", ha="left", color=colors[e.severity])
    ax1.set_ylabel("speed [rad/s]")
    ax2.set_ylabel("torque-on-bit [kN·m]")
    ax2.set_xlabel("time [s]  (shaded: stick phases)")
    ax1.legend(loc="upper right", fontsize=8)
    if ax2.lines:
        ax2.legend(loc="upper right", fontsize=8)
    if not res.summary["observer"]["estimated"]:
        ax2.text(0.5, 0.5, "no observer estimate:\n" + res.summary["observer"]["reason"], transform=ax2.transAxes,
                 ha="center", va="center", fontsize=9, wrap=True)
    ax1.set_title(title or "stick-slip analysis")
    ax1.grid(alpha=0.3)
    ax2.grid(alpha=0.3)
    fig.tight_layout()
    try:
        fig.savefig(path, dpi=90)
    except OSError as err:
        raise BagError(f"{path}: cannot write: {err.strerror or err}") from None
    finally:
        plt.close(fig)


def write_results_mcap(res: AnalysisResult, path: Path) -> int:
    """The live observer's topics (estimate/bit, estimate/state, stick_slip) for the whole log,
    stamped as the input, as an MCAP file (profile ros2) to open beside the log in Foxglove."""
    from mcap.writer import CompressionType, Writer

    from drillstring_sim import topics as T
    from drillstring_sim.bagwriter import SENSOR_QOS_YAML, message_definition

    from drillstring_sim.cdr import encode_joint_states
    from .node_messages import event_array_cdr

    if res.z is None:
        return 0
    sig = res.signals
    names = list(res.state_names)
    ok = np.all(np.isfinite(res.z), axis=1)
    t_ns = sig.t_ns[ok]
    z = res.z[ok]
    iw, ib, it = names.index("twist"), names.index("bit_speed"), names.index("torque_on_bit")
    n = 0
    try:
        fh = open(path, "wb")  # noqa: SIM115
    except OSError as err:
        raise BagError(f"{path}: cannot write: {err.strerror or err}") from None
    with fh:
        w = Writer(fh, compression=CompressionType.ZSTD)
        w.start(profile="ros2", library="drillstring_monitor analyze")
        js = w.register_schema(T.JOINT_STATE, "ros2msg", message_definition(T.JOINT_STATE).encode())
        da = w.register_schema(T.DIAGNOSTIC_ARRAY, "ros2msg", message_definition(T.DIAGNOSTIC_ARRAY).encode())
        meta = {"offered_qos_profiles": SENSOR_QOS_YAML}
        c_bit = w.register_channel(T.ESTIMATE_BIT, "cdr", js, meta)
        c_state = w.register_channel(T.ESTIMATE_STATE, "cdr", js, meta)
        c_ev = w.register_channel(T.STICK_SLIP, "cdr", da, meta)
        events = sorted(res.detection.events, key=lambda e: e.time)
        ei = 0
        block = 100_000  # encode and write in blocks: no whole-log list of messages
        for lo in range(0, t_ns.size, block):
            hi = min(t_ns.size, lo + block)
            tb, zb = t_ns[lo:hi], z[lo:hi]
            bit = encode_joint_states(tb, T.FRAME_ID, [T.BIT_JOINT], [np.full(tb.size, np.nan) - zb[:, iw]], [zb[:, ib]], [zb[:, it]])
            state = encode_joint_states(tb, T.FRAME_ID, names, [zb[:, j] for j in range(len(names))], None, None)
            for k in range(tb.size):
                t = int(tb[k])
                w.add_message(c_bit, t, bit[k], t)
                w.add_message(c_state, t, state[k], t)
                n += 2
                while ei < len(events) and events[ei].time * 1e9 <= t:
                    w.add_message(c_ev, t, event_array_cdr(events[ei], t), t)
                    ei += 1
                    n += 1
        for e in events[ei:]:
            t = int(round(e.time * 1e9))
            w.add_message(c_ev, t, event_array_cdr(e, t), t)
            n += 1
        w.finish()
    return n
