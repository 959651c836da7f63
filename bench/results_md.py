"""The writer of bench/RESULTS.md: the whole file, rendered from bench/RESULTS.json alone.

`make bench` (`python bench/run.py`) measures, stores the figures in RESULTS.json and writes
RESULTS.md with ``render``; `python bench/run.py --render` rewrites RESULTS.md from RESULTS.json
without measuring. Nothing in RESULTS.md is written by hand: measurements made otherwise (paired
before/after runs, accuracy tables, one-off sweeps) are dated entries of bench/JOURNAL.md, which
no command rewrites. Standard library only, so a test can render the file anywhere.
"""

from __future__ import annotations

import json
from pathlib import Path

HERE = Path(__file__).resolve().parent
INTRO = (
    "This file is written whole by `make bench` (`python bench/run.py`) from `bench/RESULTS.json`: do not "
    "edit it, the next run replaces every line (`python bench/run.py --render` rewrites it from the JSON "
    "without measuring). Measurements made by hand (paired before/after runs, accuracy tables, sweeps) "
    "are the dated entries of [`bench/JOURNAL.md`](JOURNAL.md).\n"
)
META = ("measured_at", "written")  # the keys of RESULTS.json that are not a benchmark's figures


def _simulator(res: dict) -> list[str]:
    L: list[str] = []
    s = res["simulator"]
    m = s["metrics"]
    L += [
        "## Simulator (voltage-step, 1 ms step, 100 Hz output)\n",
        "| implementation | simulated | wall (min of runs) | real-time factor | SSI | period |",
        "|---|---|---|---|---|---|",
        f"| hybrid exact (ours) | {s['long_duration_s']:.0f} s | {s['ours_long_s']:.2f} s | "
        f"{s['rt_factor_long']:.0f}x | | |",
        f"| hybrid exact (ours) | {s['peer_duration_s']:.0f} s | {s['ours_s']:.3f} s | "
        f"{s['peer_duration_s'] / s['ours_s']:.0f}x | {m['hybrid'][0]:.3f} | {m['hybrid'][1]:.2f} s |",
        f"| solve_ivp RK45, max_step 1 ms | {s['peer_duration_s']:.0f} s | {s['ivp_s']:.1f} s | "
        f"{s['peer_duration_s'] / s['ivp_s']:.1f}x | {m['solve_ivp'][0]:.3f} | {m['solve_ivp'][1]:.2f} s |",
        f"| fixed-step RK4 loop, 1 ms | {s['peer_duration_s']:.0f} s | {s['rk4_s']:.1f} s | "
        f"{s['peer_duration_s'] / s['rk4_s']:.1f}x | {m['rk4'][0]:.3f} | {m['rk4'][1]:.2f} s |",
        "",
        f"Ours is **{s['speedup_vs_ivp']:.0f}x** faster than solve_ivp (target ≥ 20x) and {s['speedup_vs_rk4']:.0f}x "
        "faster than RK4 on the same "
        f"{s['peer_duration_s']:.0f} s; {s['rt_factor_long']:.0f}x real time over {s['long_duration_s']:.0f} s "
        "(target ≥ 500x). The peers run on "
        f"{s['peer_duration_s']:.0f} s, not 1 h: at their speed 1 h would take "
        f"{3600 / s['peer_duration_s'] * s['ivp_s'] / 60:.0f} min (solve_ivp). "
        "All three use Dv = 0.02 rad/s so a fixed 1 ms step can stick.\n",
    ]
    return L


def _observer(res: dict) -> list[str]:
    L: list[str] = []
    o = res["observer"]
    L += [
        "## Batch observer (kalman, 100 Hz samples)\n",
        "| implementation | samples | wall | samples/s | max difference vs ours |",
        "|---|---|---|---|---|",
        f"| ours: modal form + lfilter (min of 3; median {o.get('ours_median_s', o['ours_s']):.2f} s) | "
        f"{o['samples']:,} | {o['ours_s']:.2f} s | {o['ours_rate'] / 1e6:.1f} M/s | - |",
        f"| scipy.signal.dlsim, same discrete system | {o['samples']:,} | {o['dlsim_s']:.1f} s | "
        f"{o['dlsim_rate'] / 1e6:.2f} M/s | {o['max_rel_diff_dlsim']:.1e} |",
        f"| streaming `step` loop | {o['stream_samples']:,} | {o['stream_s']:.1f} s | {o['stream_rate'] / 1e3:.0f} "
        f"k/s | {o['max_rel_diff_stream']:.1e} |",
        "",
        f"Differences are the largest over the run of |Δz| / max|z| per state (target ≤ 1e-9). Target ≥ 5 M samples/s: "
        f"**{o['ours_rate'] / 1e6:.1f} M/s**, {o['ours_rate'] / o['dlsim_rate']:.0f}x dlsim. The first of the 3 runs "
        "in a fresh process is the slowest: on this VM, "
        "first-touching the 400 MB output costs up to ~1 s (page faults), which the later runs reuse.\n",
    ]
    return L


def _analyze(res: dict) -> list[str]:
    L: list[str] = []
    a = res["analyze"]
    b = a["breakdown"]
    L += [
        f"## drillstring_analyze on a {a['duration_s'] / 3600:.3g} h log at 100 Hz (made by the simulator)\n",
        "| what | wall |",
        "|---|---|",
        f"| drillstring_analyze, whole process (min of runs) | **{a['ours_s']:.2f} s** (target ≤ 10 s) |",
        f"| plain loop: rosbags AnyReader + deserialize of the same 3 topics (no analysis) | {a['plain_loop_s']:.2f} "
        "s |",
        "",
        "Where the time goes (inside the process, from summary.json `timing_s`): "
        + ", ".join(f"{k} {v:.2f} s" for k, v in b.items())
        + f"; process start-up, imports and exit {a['ours_s'] - b.get('total', 0.0):.2f} s. "
        "`read` is reading the bag (indexed MCAP: chunks read, CRC-checked, decompressed and walked; rosbags for "
        "other logs), `decode` our CDR-to-array extraction, `align` putting "
        "the signals on the surface speed's stamps; `write` is results.mcap (two messages per sample at 10 Hz, "
        "every sample with `--results-mcap full`), estimates.parquet (every sample), events.csv and stick_phases.csv; "
        f"`figure` is report.png. The log goes through in chunks of {_chunk({'analyze': a})} samples, so these "
        "phases interleave.\n",
    ]
    return L


def _chunk(mm: dict) -> str:
    """The log reader's chunk of the memory measurement, as 2^k (2^17 before it was recorded, 2026-12-24)."""
    sizes = {int(v.get("chunk", 1 << 17)) for v in mm.values()} or {1 << 17}
    return "/".join(f"2^{size.bit_length() - 1}" for size in sorted(sizes))


def _memory(res: dict) -> list[str]:
    L: list[str] = []
    mm = res["memory"]
    L += ["## Scale and memory\n", "| log | samples per signal | bag | wall | peak RSS |", "|---|---|---|---|---|"]
    for k, v in mm.items():
        L.append(
            f"| {k} ({v['duration_s']:.0f} s) | {v['samples']:,} | {v['bag_mb']:.0f} MB | {v['wall_s']:.1f} s | "
            f"{v['peak_rss_mb']:.0f} MB |"
        )
    ks = list(mm)
    if len(ks) == 2:
        a, b = mm[ks[0]], mm[ks[1]]

        def per_sample(v):  # µs per sample of the work that scales: the process minus start-up and figure
            return (v["timing"]["total"] - v["timing"].get("figure", 0.0)) / v["samples"] * 1e6

        L += [
            "",
            f"Time grows {b['wall_s'] / a['wall_s']:.1f}x for {b['samples'] / a['samples']:.1f}x the samples: linear "
            "in the "
            f"samples ({per_sample(b):.2f} vs {per_sample(a):.2f} µs per sample without start-up and figure) plus a "
            "fixed "
            f"{a['wall_s'] - a['timing']['total'] + a['timing'].get('figure', 0.0):.1f} s (process start-up and exit, "
            "report.png). "
            f"Peak RSS grows {b['peak_rss_mb'] / a['peak_rss_mb']:.2f}x: memory is bounded by the chunk "
            f"({_chunk(mm)} samples read, "
            "observed, detected and written at a time), not by the log. What does grow with the log is the result "
            "itself: events, stick "
            "phases and cycles (one each per stick-slip cycle, ~25 000 a day of continuous stick-slip) and one "
            "8-byte SSI per 0.5 s "
            "block for the percentile: a few MB a day. 24 h split: "
            + ", ".join(f"{k} {v:.0f} s" for k, v in b["timing"].items())
            + ".\n",
        ]
    return L


def _latency(res: dict) -> list[str]:
    L: list[str] = []
    L += [
        "## Live latency: measurement stamp → estimate received (separate processes, loopback DDS)\n",
        "| input rate | observer p50 | observer p99 | echo p50 | echo p99 | p99 ratio |",
        "|---|---|---|---|---|---|",
    ]
    for k, v in res["latency"].items():
        if k == "node_work":
            continue
        o, e = v["observer"], v["echo"]
        L.append(
            f"| {k} | {o['p50_ms']:.3f} ms | {o['p99_ms']:.3f} ms | {e['p50_ms']:.3f} ms | {e['p99_ms']:.3f} ms | "
            f"{o['p99_ms'] / e['p99_ms']:.1f}x |"
        )
    verdicts = []
    for k, v in res["latency"].items():
        if k == "node_work":
            continue
        o, e = v["observer"]["p99_ms"], v["echo"]["p99_ms"]
        verdicts.append(
            f"{k}: p99 {o:.2f} ms, {'met' if o <= 2.0 else '**missed**'} (≤ 2 ms); {o / e:.1f}x echo, "
            f"{'met' if o <= 3 * e else '**missed**'} (≤ 3x)"
        )
    L.append(
        "\n"
        + "; ".join(verdicts)
        + ". The 1 kHz p99 varies between runs on this VM, the echo's too: one run is not the verdict "
        "(docs/analysis.md gives the spread of a day's runs)."
    )
    L.append(
        "\nTargets: p99 ≤ 2 ms and ≤ 3x the echo. The echo node relays the joint state unchanged; the observer pairs "
        "it with the "
        "power message, runs the streaming observer and detector and publishes the estimate (the full state only "
        "when subscribed).\n"
    )
    w = res["latency"].get("node_work")
    if w:
        L.append(
            "The node's own work per sample (both callbacks, pairing, observer, detector, publish; called "
            "in-process, no executor, "
            f"no network): p50 {w['p50_ms']:.3f} ms, p99 {w['p99_ms']:.3f} ms. The rest of the latency is the rclpy "
            "executor waking "
            "for two messages per sample and loopback DDS, shared with the probe on 2 cores; the echo's own p99 is "
            "the floor.\n"
        )
    return L


def _recorder(res: dict) -> list[str]:
    L: list[str] = []
    r = res["recorder"]
    L += [
        "## Recorder: 5 topics × 1 kHz, reliable\n",
        f"{r['seconds']:.0f} s: {r['published_per_topic']:,} messages published per topic, "
        f"lost {r['lost']} (target 0); recorder CPU {100 * r['cpu_share']:.0f} % of one core.\n",
    ]
    return L


SECTIONS = {
    "simulator": _simulator,
    "observer": _observer,
    "analyze": _analyze,
    "memory": _memory,
    "latency": _latency,
    "recorder": _recorder,
}  # the order of the file's sections; each benchmark of bench/run.py is one


def _header(res: dict) -> list[str]:
    written = res.get("written", {})
    stamps = res.get("measured_at", {})
    when = ", ".join(f"{k} {stamps.get(k, 'in an earlier run')}" for k in res if k not in META)
    quick = written.get("quick", False)
    return [
        "# Benchmark results\n",
        INTRO,
        f"{'QUICK SMOKE RUN (tiny sizes, not the figures)' if quick else 'Written'}: "
        f"{written.get('at', 'at an unknown time')} on {written.get('machine', 'an unknown machine')}. Measured: "
        f"{when}.",
        "Reproduce: `make bench` (or `python bench/run.py`). Every ratio is against a peer measured in the same run "
        "on the same data.\n",
    ]


def render(res: dict) -> str:
    """RESULTS.md for the figures ``res`` (RESULTS.json's content): a header, then one section
    per benchmark present, each with the command that measures it again."""
    L = _header(res)
    stamps = res.get("measured_at", {})
    for name, section in SECTIONS.items():
        if name in res:
            lines = section(res)
            when = f" (measured {stamps[name]})" if name in stamps else ""
            lines.insert(1, f"Reproduce: `python bench/run.py --only {name}`{when}.\n")
            L += lines
    return "\n".join(L) + "\n"


def main() -> int:
    """Rewrite bench/RESULTS.md from bench/RESULTS.json."""
    res = json.loads((HERE / "RESULTS.json").read_text())
    (HERE / "RESULTS.md").write_text(render(res))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
