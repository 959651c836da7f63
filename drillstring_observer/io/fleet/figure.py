"""fleet.png: stick-slip share per rig over time, what the fleet engineer opens first (file adapter).

Top: each log is a horizontal segment over the time it covers, at its stick-slip share (time
in mild or severe stick-slip over all classified time), one colour per rig; wall-clock logs on
a UTC date axis, logs in simulated time one after another per rig (hours of log). Bottom: each
rig's share over all its logs (time-weighted, severe stacked on mild), with its count of logs
read and failed.
"""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path

import numpy as np

from drillstring_observer.io.fleet.rows import OK
from drillstring_observer.io.units import is_wall_clock


def _spans(rows: list[dict], wall: bool) -> dict[str, list[tuple[float, float, float]]]:
    """rig -> [(x start, x end, share %)]: days since the epoch (wall clock) or hours of log."""
    out: dict[str, list] = defaultdict(list)
    at: dict[str, float] = defaultdict(float)
    for r in sorted(rows, key=lambda r: (r["rig"], r["start_time_s"] or 0.0, r["log"])):
        share = r["stick_slip_share"]
        dur = r["duration_s"] or 0.0
        if wall:
            import matplotlib.dates as mdates

            epoch = float(mdates.date2num(np.datetime64("1970-01-01T00:00:00")))
            a = r["start_time_s"] / 86400.0 + epoch
            b = a + dur / 86400.0
        else:
            a = at[r["rig"]]
            b = a + dur / 3600.0
            at[r["rig"]] = b
        out[r["rig"]].append((a, b, 100.0 * share if share is not None else np.nan))
    return out


def _per_rig(rows: list[dict], rigs: list[str]) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """Time-weighted mild and severe share [%] per rig, and its 'n read / m failed' label."""
    mild, severe, labels = [], [], []
    for rig in rigs:
        mine = [r for r in rows if r["rig"] == rig]
        ok = [r for r in mine if r["status"] == OK]
        tot = sum((r["time_none_s"] or 0) + (r["time_mild_s"] or 0) + (r["time_severe_s"] or 0) for r in ok)
        mild.append(100.0 * sum(r["time_mild_s"] or 0 for r in ok) / tot if tot else 0.0)
        severe.append(100.0 * sum(r["time_severe_s"] or 0 for r in ok) / tot if tot else 0.0)
        bad = len(mine) - len(ok)
        labels.append(f"{len(ok)} read" + (f", {bad} failed" if bad else ""))
    return np.array(mild), np.array(severe), labels


def draw_fleet(rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = [r for r in rows if r["status"] == OK and r["duration_s"]]
    rigs = sorted({r["rig"] for r in rows})
    wall = bool(ok) and all(is_wall_clock(r["start_time_s"]) for r in ok)
    fig, (ax_t, ax_r) = plt.subplots(2, 1, figsize=(12, 8), height_ratios=(1.6, 1.0), constrained_layout=True)
    colours = {rig: plt.cm.tab10(k % 10) for k, rig in enumerate(rigs)}
    for rig, spans in _spans(ok, wall).items():
        for k, (a, b, share) in enumerate(spans):
            ax_t.hlines(share, a, b, colors=[colours[rig]], lw=4, label=rig if k == 0 else None)
        ax_t.plot([(a + b) / 2 for a, b, _ in spans], [s for _, _, s in spans], color=colours[rig], lw=0.8, alpha=0.6)
    ax_t.set_ylabel("stick-slip share of the log [%]")
    ax_t.set_ylim(-2, 102)
    if wall:
        import datetime

        import matplotlib.dates as mdates

        loc = mdates.AutoDateLocator(tz=datetime.UTC)
        ax_t.xaxis.set_major_locator(loc)
        ax_t.xaxis.set_major_formatter(mdates.ConciseDateFormatter(loc, tz=datetime.UTC))
        ax_t.set_xlabel("time [UTC]")
    else:
        ax_t.set_xlabel("hours of log, each rig's logs one after another (simulated time, no dates)")
    ax_t.set_title(
        f"stick-slip per rig: {len(rows)} logs, {len(ok)} read, "
        f"{len(rows) - len([r for r in rows if r['status'] == OK])} failed"
    )
    if ok:
        ax_t.legend(loc="upper left", ncols=min(len(rigs), 6), fontsize="small")
    mild, severe, labels = _per_rig(rows, rigs)
    x = np.arange(len(rigs))
    ax_r.bar(x, mild, color="tab:orange", label="mild")
    ax_r.bar(x, severe, bottom=mild, color="tab:red", label="severe")
    for k, text in enumerate(labels):
        ax_r.annotate(
            text, (x[k], mild[k] + severe[k]), xytext=(0, 3), textcoords="offset points", ha="center", fontsize="small"
        )
    ax_r.set_xticks(x, rigs, rotation=30 if len(rigs) > 8 else 0)
    ax_r.set_ylabel("share of the rig's logged time [%]")
    ax_r.set_ylim(0, max(10.0, float(np.max(mild + severe, initial=0.0)) * 1.2))
    ax_r.legend(loc="upper right", fontsize="small")
    for ax in (ax_t, ax_r):
        ax.grid(alpha=0.3)
    tmp = path.with_name(f".{path.name}.partial.png")
    fig.savefig(tmp, dpi=100)
    plt.close(fig)
    tmp.replace(path)
