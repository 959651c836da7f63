"""Speed of the exact hybrid simulator alone, and a sample-by-sample comparison of two trees.

    python bench/sim_speed.py time [--duration 3600] [--scenario voltage-step] [--repeat 3]
    python bench/sim_speed.py dump OUT.npz [--duration 600] [--scenarios NAME ...]  # every preset's truth samples
    python bench/sim_speed.py compare OLD.npz NEW.npz            # max |difference| per field

Run with PYTHONPATH set to the tree to measure (``PYTHONPATH=/path/to/tree python bench/sim_speed.py ...``),
so an old and a new tree can be timed and compared with the same script.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from drillstring_sim.core.samples import Samples
from drillstring_sim.core.scenarios import preset, presets, simulate

FIELDS = tuple(Samples.__dataclass_fields__)


def cmd_time(args: argparse.Namespace) -> int:
    sc = preset(args.scenario)
    walls, cpus = [], []
    for _ in range(args.repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        simulate(sc, rate=args.rate, step=args.step, duration=args.duration)
        walls.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
    best = min(walls)
    print(
        f"{args.scenario}: {args.duration:.0f} s at {args.rate:g} Hz, step {args.step:g} s: wall min {best:.3f} s of "
        f"{args.repeat} "
        f"(median {float(np.median(walls)):.3f} s), CPU min {min(cpus):.3f} s; {args.duration / best:.0f}x real time"
    )
    return 0


def cmd_dump(args: argparse.Namespace) -> int:
    out = {}
    for name in args.scenarios or sorted(presets()):
        tr = simulate(preset(name), rate=args.rate, step=args.step, duration=args.duration)
        for f in FIELDS:
            out[f"{name}/{f}"] = getattr(tr.truth, f)
    np.savez_compressed(args.out, **out)
    print(f"{args.out}: {len(out) // len(FIELDS)} scenarios of {args.duration:g} s")
    return 0


def cmd_compare(args: argparse.Namespace) -> int:
    a, b = np.load(args.old), np.load(args.new)
    worst = 0.0
    for key in sorted(a.files):
        x, y = a[key].astype(float), b[key].astype(float)
        if x.shape != y.shape:
            print(f"{key}: shapes differ {x.shape} vs {y.shape}")
            return 1
        d = float(np.max(np.abs(x - y))) if x.size else 0.0
        rel = d / max(float(np.max(np.abs(x))), 1e-300)
        worst = max(worst, rel)
        print(f"{key:32s} max |diff| {d:.3e}  relative to max |value| {rel:.3e}")
    print(f"worst relative difference {worst:.3e}")
    return 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    for name in ("time", "dump"):
        p = sub.add_parser(name)
        p.add_argument("--duration", type=float, default=3600.0 if name == "time" else 600.0)
        p.add_argument("--rate", type=float, default=100.0)
        p.add_argument("--step", type=float, default=1e-3)
    sub.choices["time"].add_argument("--scenario", default="voltage-step")
    sub.choices["time"].add_argument("--repeat", type=int, default=3)
    sub.choices["dump"].add_argument("out")
    sub.choices["dump"].add_argument("--scenarios", nargs="*", default=None, help="presets (default all)")
    p = sub.add_parser("compare")
    p.add_argument("old")
    p.add_argument("new")
    args = ap.parse_args(argv)
    return {"time": cmd_time, "dump": cmd_dump, "compare": cmd_compare}[args.cmd](args)


if __name__ == "__main__":
    sys.exit(main())
