"""Rig exports made from a simulated run (samples, tests, benchmarks): a recorder CSV with
a units row (rpm, kN.m, klbf, A, V; -999.25 for missing values; time in seconds or ISO
8601), a WITSML 1.4.1.1 ``<logs>`` document in numbered files of ``rows_per_file`` rows
(rotation in c/s, torque in N.m), and a LAS 2.0 file with a time index. File adapter.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from drillstring_sim.core.scenarios import Trajectory

RPM = 2 * np.pi / 60  # rad/s per rpm
KLBF = 4448.2216152605  # N per klbf
NULL = -999.25
EPOCH_S = 1_797_000_000  # a 2026 wall-clock start (UTC), as a rig logger would stamp
WITSML_NS = "http://www.witsml.org/schemas/1series"

CSV_MAP = """\
# a rig recorder's CSV (made by bags.rig_exports): units from the units row
time: {column: Time}
signals:
  surface_speed:  {column: SURF_RPM}
  surface_torque: {column: TORQUE_AVG}
  motor_current:  {column: MOTOR_I}
  motor_voltage:  {column: MOTOR_V}
  weight_on_bit:  {column: WOB_AVG}
"""
WITSML_MAP = """\
# a WITSML 1.4.1.1 log (made by bags.rig_exports): units from logCurveInfo
time: {column: TIME}
signals:
  surface_speed:  {column: RPM_SURF}
  surface_torque: {column: TQ_SURF}
  motor_current:  {column: MTR_I}
  motor_voltage:  {column: MTR_V}
  weight_on_bit:  {column: WOB}
"""
LAS_MAP = """\
# a LAS 2.0 log with a time index (made by bags.rig_exports)
time: {column: TIME}
signals:
  surface_speed:  {column: RPM}
  surface_torque: {column: TORQUE}
  motor_current:  {column: CURRENT}
  motor_voltage:  {column: VOLTAGE}
  weight_on_bit:  {column: WOB}
"""


def _rows(traj: Trajectory, rate: float, duration: float | None):
    t = traj.t
    step = max(1, int(round((1.0 / rate) / (t[1] - t[0]))))
    idx = np.arange(0, t.size, step)
    if duration is not None:
        idx = idx[t[idx] <= duration + 1e-9]
    return idx


def write_csv(
    path: str | Path,
    traj: Trajectory,
    rate: float = 100.0,
    iso: bool = False,
    null_every: int = 0,
    duration: float | None = None,
) -> Path:
    """The recorder CSV: header, units row, one row per sample."""
    path = Path(path)
    idx = _rows(traj, rate, duration)
    tr = traj.truth
    rpm = traj.surface_speed[idx] / RPM
    knm = traj.motor_torque[idx] / 1000.0
    if null_every:
        rpm[null_every // 2 :: null_every] = NULL
        knm[null_every // 3 :: null_every] = NULL
    cols = [rpm, knm, traj.motor_current[idx], tr.voltage[idx], tr.wob[idx] / KLBF]
    body = np.column_stack(cols)
    t = traj.t[idx]
    if iso:
        stamps = (np.datetime64(EPOCH_S, "s") + np.round(t * 1e3).astype("timedelta64[ms]")).astype(str)
        times = np.char.add(stamps, "Z")
    else:
        times = np.char.mod("%.3f", t)
    num = [",".join(r) for r in np.char.mod("%.6g", body)]
    with open(path, "w", encoding="utf8") as fh:
        fh.write("Time,SURF_RPM,TORQUE_AVG,MOTOR_I,MOTOR_V,WOB_AVG\n")
        fh.write(("iso8601" if iso else "s") + ",rpm,kN.m,A,V,klbf\n")
        fh.write("\n".join(f"{a},{b}" for a, b in zip(times, num)))
        fh.write("\n")
    return path


SIM_CURVES = (
    ("TIME", "s", "date time"),
    ("RPM_SURF", "c/s", "double"),
    ("TQ_SURF", "N.m", "double"),
    ("MTR_I", "A", "double"),
    ("MTR_V", "V", "double"),
    ("WOB", "kN", "double"),
)


def witsml_header(n_rows: int, first: str, last: str, curves=SIM_CURVES) -> str:
    """A WITSML 1.4.1.1 ``<logs>`` document up to its ``<data>`` rows: (mnemonic, unit, type) per curve."""
    info = "".join(
        f'<logCurveInfo uid="{m}"><mnemonic>{m}</mnemonic><unit>{u}</unit><typeLogData>{d}</typeLogData></logCurveInfo>'
        for m, u, d in curves
    )
    return (
        f'<?xml version="1.0" encoding="UTF-8"?>\n<logs xmlns="{WITSML_NS}" version="1.4.1.1">'
        '<log uidWell="W1" uidWellbore="WB1" uid="L1"><nameWell>Sim</nameWell><nameWellbore>Sim</nameWellbore>'
        f"<name>surface</name><indexType>date time</indexType><startDateTimeIndex>{first}</startDateTimeIndex>"
        f"<endDateTimeIndex>{last}</endDateTimeIndex><indexCurve>TIME</indexCurve><nullValue>{NULL}</nullValue>"
        f"{info}<logData><mnemonicList>{','.join(c[0] for c in curves)}</mnemonicList>"
        f"<unitList>{','.join(c[1] for c in curves)}</unitList>"
    )


def write_witsml(
    folder: str | Path,
    traj: Trajectory,
    rate: float = 100.0,
    rows_per_file: int = 10_000,
    duration: float | None = None,
) -> list[Path]:
    """The log as numbered WITSML files ``log_0001.xml``.. that continue one another."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    idx = _rows(traj, rate, duration)
    tr = traj.truth
    stamps = (np.datetime64(EPOCH_S, "s") + np.round(traj.t[idx] * 1e3).astype("timedelta64[ms]")).astype(str)
    body = np.column_stack(
        [
            traj.surface_speed[idx] / (2 * np.pi),
            traj.motor_torque[idx],
            traj.motor_current[idx],
            tr.voltage[idx],
            tr.wob[idx] / 1000.0,
        ]
    )
    num = [",".join(r) for r in np.char.mod("%.6g", body)]
    out = []
    for k, a in enumerate(range(0, idx.size, rows_per_file), start=1):
        b = min(a + rows_per_file, idx.size)
        p = folder / f"log_{k:04d}.xml"
        rows = "".join(f"<data>{s}Z,{v}</data>" for s, v in zip(stamps[a:b], num[a:b]))
        p.write_text(
            witsml_header(b - a, stamps[a] + "Z", stamps[b - 1] + "Z") + rows + "</logData></log></logs>\n",
            encoding="utf8",
        )
        out.append(p)
    return out


def write_las(path: str | Path, traj: Trajectory, rate: float = 100.0, duration: float | None = None) -> Path:
    """A LAS 2.0 file: ~Curve TIME (s) first, RPM (rpm), TORQUE (kN.m), CURRENT (A), VOLTAGE (V), WOB (t)."""
    path = Path(path)
    idx = _rows(traj, rate, duration)
    tr = traj.truth
    t = traj.t[idx]
    body = np.column_stack(
        [
            t,
            traj.surface_speed[idx] / RPM,
            traj.motor_torque[idx] / 1000.0,
            traj.motor_current[idx],
            tr.voltage[idx],
            tr.wob[idx] / 9806.65,
        ]
    )
    head = (
        "~Version Information\n VERS.   2.0 : CWLS LOG ASCII STANDARD - VERSION 2.0\n WRAP.   NO  : ONE LINE PER STEP\n"
        "~Well Information\n"
        f" STRT.s   {t[0]:.3f} : START\n STOP.s   {t[-1]:.3f} : STOP\n STEP.s   {t[1] - t[0]:.3f} : STEP\n"
        f" NULL.    {NULL} : NULL VALUE\n WELL.    SIM : WELL\n"
        "~Curve Information\n TIME.s : elapsed time\n RPM.rpm : surface rotary speed\n TORQUE.kN.m : surface torque\n"
        " CURRENT.A : motor current\n VOLTAGE.V : motor voltage\n WOB.t : weight on bit\n~A\n"
    )
    lines = [" ".join(r) for r in np.char.mod("%.6g", body[:, 1:])]
    with open(path, "w", encoding="utf8") as fh:
        fh.write(head)
        fh.write("\n".join(f"{a:.3f} {b}" for a, b in zip(t, lines)))
        fh.write("\n")
    return path
