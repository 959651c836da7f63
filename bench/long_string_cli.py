"""Long strings through the tools, as a user runs them: `python bench/long_string_cli.py [--preset NAME]`.

A distributed-string log (``drillstring_sim.core.distributed``, the house noise, 100 Hz) written as a rig's CSV
export (time, surface speed, surface torque), then ``drillstring_analyze`` on it twice: with a parameters file that
gives the string's ``geometry:`` (the analysis then takes the wave relation where τ is long) and with one that
gives only the same string's lumped fields (today's two-inertia model). Printed: the bit-speed RMS error of the
tool's ``estimates.csv`` against the simulated bit, in rad/s and in % of the mean surface speed, and the model
the summary names (``observer.string_model``).
"""

from __future__ import annotations

import argparse
import csv
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from drillstring_sim.core.distributed import simulate_string, string_preset
from drillstring_sim.core.params import from_geometry
from drillstring_sim.io.config import geometry_yaml

MAP = "time: {column: Time, unit: s}\nsignals:\n  surface_speed: {column: SURF}\n  surface_torque: {column: TORQUE}\n"


def run_tool(work: Path, params: Path, name: str) -> tuple[np.ndarray, dict]:
    out = work / name
    cmd = [str(Path(sys.executable).with_name("drillstring_analyze")), str(work / "log.csv"), "--map"]
    cmd += [str(work / "map.yaml"), "--params", str(params), "--output", str(out), "--csv", "--force", "--quiet"]
    subprocess.run(cmd, check=True)
    with open(out / "estimates.csv") as fh:
        rows = list(csv.DictReader(fh))
    bit = np.array([float(r["bit_speed_est_rad_s"] or "nan") for r in rows])
    return bit, json.loads((out / "summary.json").read_text())


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="string-3km", help="a distributed-string preset (string_presets())")
    a = ap.parse_args(argv)
    scn = string_preset(a.preset)
    log = simulate_string(scn)
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        table = np.column_stack([log.t, log.surface_speed_measured, log.drive_torque_measured])
        np.savetxt(work / "log.csv", table, delimiter=",", header="Time,SURF,TORQUE\ns,rad/s,N.m", comments="")
        (work / "map.yaml").write_text(MAP)
        (work / "geometry.yaml").write_text(geometry_yaml(scn.geometry))
        lumped = from_geometry(scn.geometry).as_dict()
        (work / "lumped.yaml").write_text("".join(f"{k}: {v!r}\n" for k, v in lumped.items()))
        print(
            f"{a.preset}: {log.t[-1]:.0f} s at {log.rate:g} Hz, mean surface speed {np.mean(log.top_speed):.2f} rad/s",
            flush=True,
        )
        for name in ("geometry", "lumped"):
            bit, summary = run_tool(work, work / f"{name}.yaml", name)
            m = np.isfinite(bit) & (log.t >= 5.0)
            rms = float(np.sqrt(np.mean((bit[m] - log.bit_speed[m]) ** 2)))
            sm = summary["observer"].get("string_model")
            model = f"{sm['kind']}: {sm['why']}" if sm else "lumped (no geometry given)"
            pct = 100 * rms / np.mean(log.top_speed)
            print(f"  --params with {name:8s}: bit speed RMS {rms:.3f} rad/s ({pct:.1f} %), {model}")
            cred = summary.get("credibility", {}).get("reason", "")
            print(f"    credible: {summary.get('estimate_credible')} ({cred})", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
