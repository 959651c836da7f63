"""Regenerate the sample bags of bags/ (`make bags`): the paper's scenarios as the simulator
writes them (100 Hz, sensor noise σ(Ωt) = 0.01 rad/s, σ(i) = 0.1 A) and one rig-style field
log (ROS 1 .bag, Float64 in rpm and kN·m, -999.25 for missing values) with its map."""

from __future__ import annotations

import dataclasses
import shutil
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

from bags.field_log import FIELD_MAP, write_field_log
from bags.rig_exports import CSV_MAP, LAS_MAP, WITSML_MAP, write_csv, write_las, write_witsml
from drillstring_sim.core.scenarios import SensorNoise, preset, simulate
from drillstring_sim.io.sim_bag import write_trajectory

NOISE = SensorNoise(surface_speed=0.01, motor_current=0.1)


def main() -> None:
    for name in ("voltage-step", "wob-step", "damping", "perturbed-wob"):
        out = HERE / name
        shutil.rmtree(out, ignore_errors=True)
        traj = simulate(dataclasses.replace(preset(name), noise=NOISE), rate=100.0)
        write_trajectory(traj, out)
        size = sum(f.stat().st_size for f in out.iterdir())
        print(f"{out.name}/: {size / 1e6:.2f} MB")
    traj = simulate(dataclasses.replace(preset("voltage-step"), noise=NOISE), rate=100.0)
    field = HERE / "field_hf.bag"
    field.unlink(missing_ok=True)
    write_field_log(field, traj, rate=50.0, null_every=97)
    (HERE / "field_map.yaml").write_text(FIELD_MAP)
    print(f"{field.name}: {field.stat().st_size / 1e6:.2f} MB (+ field_map.yaml)")
    exports(traj)


def exports(traj) -> None:
    """Rig exports of the first 30 s (each file < 300 kB): CSV with a units row, WITSML in two files, LAS."""
    csv = write_csv(HERE / "rig_export.csv", traj, null_every=97, duration=30.0)
    (HERE / "rig_export_csv.yaml").write_text(CSV_MAP)
    folder = HERE / "rig_export_witsml"
    shutil.rmtree(folder, ignore_errors=True)
    files = write_witsml(folder, traj, rows_per_file=1501, duration=30.0)
    (HERE / "rig_export_witsml.yaml").write_text(WITSML_MAP)
    las = write_las(HERE / "rig_export.las", traj, duration=30.0)
    (HERE / "rig_export_las.yaml").write_text(LAS_MAP)
    for f in (csv, *files, las):
        print(f"{f.relative_to(HERE)}: {f.stat().st_size / 1e3:.0f} kB")


if __name__ == "__main__":
    main()
