"""EDR-like logs made from the distributed string simulator (issue 25): what a rig's electronic drilling recorder
keeps of a well: raw samples at 1 Hz or every 3 s, 1 s or 3 s averages, or per-interval MIN/MAX/AVG channels of
the top drive's rpm and torque, with the WOB and the bit and hole depths. File adapter and test data.

The wells are field-scale strings (``drillstring_sim.core.distributed``: 5" pipe over 200 m of 9" collars, the
paper's bit-rock law, a stiff speed-controlled top drive or the paper's DC motor) whose speed set point steps
between stick-slip and smooth drilling, with a WOB that wanders ±15 % (``variation.wob_schedule``) and the house's
sensor noise: stick-slip periods from 3 to 20 s. The torque logged is the drive's (K·i), as an EDR's is.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from drillstring_sim.core.distributed import (
    DcMotor,
    StringLog,
    build_string,
    rig_geometry,
    simulate_string,
    stiff_control,
)
from drillstring_sim.core.distributed.presets import BENCH_NOISE
from drillstring_sim.core.distributed.run import StringScenario
from drillstring_sim.core.params import Geometry
from drillstring_sim.core.variation import wob_schedule

RPM = 2 * math.pi / 60
FT_LBF = 1.3558179483314004
KLBF = 4448.2216152605
NULL = -999.25
EPOCH_S = 1_797_000_000
KINDS = ("raw-1hz", "raw-3s", "avg-1s", "avg-3s", "mma-1s", "mma-3s")  # what a recorder keeps
INTERVAL = {"raw-1hz": 1.0, "raw-3s": 3.0, "avg-1s": 1.0, "avg-3s": 3.0, "mma-1s": 1.0, "mma-3s": 3.0}


@dataclass(frozen=True)
class Well:
    """A simulated well: its string, its drive's schedule (rad/s for a PI, V for the DC motor) and WOB [kg]."""

    name: str
    length: float  # m of pipe
    schedule: tuple[tuple[float, float], ...]
    duration: float = 600.0
    wob: float = 20000.0
    dc: bool = False
    collars: float = 200.0
    seed: int = 1

    @property
    def geometry(self) -> Geometry:
        return rig_geometry(self.length, self.collars)

    @property
    def depth(self) -> float:
        return self.length + self.collars

    def scenario(self, duration: float | None = None) -> StringScenario:
        g, dur = self.geometry, duration or self.duration
        drive = DcMotor(self.schedule) if self.dc else stiff_control(build_string(g, 40), self.schedule)
        period = 2.5 * (self.length / 1000.0) + 3.0  # s, roughly the stick-slip period: the WOB's time scale
        wob = wob_schedule(((0.0, self.wob),), dur, period, seed=self.seed)
        return StringScenario(self.name, g, drive, weight_on_bit=wob, duration=dur, noise=BENCH_NOISE, seed=self.seed)


def wells() -> list[Well]:
    """The validation wells: stick-slip at the low set point, smooth drilling (a decaying oscillation) at the high."""
    return [
        Well("0.5km", 500.0, ((0.0, 1.5), (200.0, 5.0), (400.0, 2.5)), collars=120.0),
        Well("1km", 1000.0, ((0.0, 2.0), (200.0, 6.0), (400.0, 3.0))),
        Well("2km", 2000.0, ((0.0, 2.0), (200.0, 7.0), (400.0, 2.5))),
        Well("3km", 3000.0, ((0.0, 2.0), (200.0, 6.0), (400.0, 3.0))),
        Well("5km", 5000.0, ((0.0, 3.0), (200.0, 8.0), (400.0, 4.0))),
        Well("7km", 7000.0, ((0.0, 3.0), (250.0, 9.0), (450.0, 4.0)), duration=700.0),
        Well("8km", 8000.0, ((0.0, 3.0), (300.0, 10.0), (500.0, 4.0)), duration=800.0, wob=25000.0, collars=300.0),
        Well("3km-dc", 3000.0, ((0.0, 60.0), (200.0, 160.0), (400.0, 90.0)), dc=True),
    ]


def simulate(well: Well, cache: Path | None = None, duration: float | None = None) -> StringLog:
    """The well's 100 Hz log (from ``cache``/<name>.npz when there, else simulated and kept there)."""
    f = cache / f"{well.name}-{duration or well.duration:g}.npz" if cache is not None else None
    scn = well.scenario(duration)
    if f is not None and f.exists():
        d = np.load(f)
        fields = {k: d[k] for k in d.files}
        return StringLog(scn, float(fields.pop("rate")), energy={}, **fields)
    log = simulate_string(scn)
    if f is not None:
        f.parent.mkdir(parents=True, exist_ok=True)
        arrays = {k: v for k, v in vars(log).items() if isinstance(v, np.ndarray)}
        np.savez(f, rate=log.rate, **arrays)
    return log


@dataclass
class Edr:
    """An EDR-like log: times [s] and channels in SI (NaN = missing); ``average`` the interval the AVG and
    averaged channels cover (0: raw samples); ``minmax`` whether MIN/MAX channels are kept."""

    kind: str
    t: np.ndarray
    rpm: np.ndarray  # rad/s
    torque: np.ndarray  # N·m
    wob: np.ndarray  # N
    bit_depth: np.ndarray  # m
    hole_depth: np.ndarray  # m
    torque_min: np.ndarray | None = None
    torque_max: np.ndarray | None = None
    rpm_min: np.ndarray | None = None
    rpm_max: np.ndarray | None = None
    bit: np.ndarray | None = None  # a downhole tool's speed [rad/s]: its sample, or the interval's mean
    bit_min: np.ndarray | None = None
    bit_max: np.ndarray | None = None
    average: float = 0.0

    def signals(self):
        """The log as the analysis reads it (``Signals``: SI, the map's names), every channel it keeps."""
        from drillstring_observer.core.analysis import Signals

        return Signals(
            t_ns=np.round(self.t * 1e9).astype(np.int64),
            surface_speed=self.rpm,
            surface_torque=self.torque,
            weight_on_bit=self.wob,
            bit_depth=self.bit_depth,
            hole_depth=self.hole_depth,
            surface_torque_min=self.torque_min,
            surface_torque_max=self.torque_max,
            surface_speed_min=self.rpm_min,
            surface_speed_max=self.rpm_max,
            bit_speed_measured=self.bit,
            bit_speed_min=self.bit_min,
            bit_speed_max=self.bit_max,
        )


def _blocks(v: np.ndarray, n: int) -> np.ndarray:
    m = v.size // n
    return v[: m * n].reshape(m, n)


def to_edr(log: StringLog, kind: str, depth: float | np.ndarray, downhole: bool = False) -> Edr:
    """What a recorder of ``kind`` keeps of the 100 Hz log (the interval's channels stamped at its end); with
    ``downhole`` a downhole tool's bit speed too (its samples, or the interval's mean, least and largest)."""
    out = _surface(log, kind, depth)
    if downhole:
        n = int(round(INTERVAL[kind] * log.rate))
        if kind.startswith("raw"):
            out.bit = log.bit_speed[np.arange(n, log.t.size, n)]
        else:
            b = _blocks(log.bit_speed[1:], n)
            out.bit, out.bit_min, out.bit_max = b.mean(axis=1), b.min(axis=1), b.max(axis=1)
    return out


def _surface(log: StringLog, kind: str, depth: float | np.ndarray) -> Edr:
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {', '.join(KINDS)}, got {kind!r}")
    n = int(round(INTERVAL[kind] * log.rate))
    depth_all = np.broadcast_to(np.asarray(depth, dtype=float), log.t.shape)
    speed, torque, wob = log.surface_speed_measured, log.drive_torque_measured, log.wob * 9.80665
    if kind.startswith("raw"):
        i = np.arange(n, log.t.size, n)
        return Edr(kind, log.t[i], speed[i], torque[i], wob[i], depth_all[i], depth_all[i])
    t = _blocks(log.t[1:], n)[:, -1]
    mean = {name: _blocks(v[1:], n).mean(axis=1) for name, v in (("s", speed), ("q", torque), ("w", wob))}
    d = _blocks(depth_all[1:], n)[:, -1]
    out = Edr(kind, t, mean["s"], mean["q"], mean["w"], d, d.copy(), average=INTERVAL[kind])
    if kind.startswith("mma"):
        out.torque_min, out.torque_max = _blocks(torque[1:], n).min(axis=1), _blocks(torque[1:], n).max(axis=1)
        out.rpm_min, out.rpm_max = _blocks(speed[1:], n).min(axis=1), _blocks(speed[1:], n).max(axis=1)
    return out


def concat(edrs: list[Edr]) -> Edr:
    """Logs of one recorder one after the other (a well drilled in stretches), each later one's times shifted on."""
    t, shift = [], 0.0
    for e in edrs:
        t.append(e.t + shift)
        shift = t[-1][-1] + (e.t[1] - e.t[0])
    names = [f.name for f in dataclasses.fields(Edr) if f.name not in ("kind", "t", "average")]
    cols = {k: None if getattr(edrs[0], k) is None else np.concatenate([getattr(e, k) for e in edrs]) for k in names}
    return Edr(edrs[0].kind, np.concatenate(t), average=edrs[0].average, **cols)


CSV_HEADER = ("Time", "RPM", "TORQUE_AVG", "TORQUE_MIN", "TORQUE_MAX", "RPM_MIN", "RPM_MAX", "WOB", "BITDEP", "DEPTH")
CSV_UNITS = ("s", "rpm", "ft.lbf", "ft.lbf", "ft.lbf", "rpm", "rpm", "klbf", "m", "m")


def field_map(edr: Edr) -> str:
    """The field map of ``write_csv``'s file for this log (the averaging interval stated)."""
    avg = f", average: {edr.average:g}" if edr.average else ""
    lines = [
        "# an EDR-like log (made by bags.edr_logs): units from the units row",
        "time: {column: Time}",
        "signals:",
        f"  surface_speed: {{column: RPM{avg}}}",
        f"  surface_torque: {{column: TORQUE_AVG{avg}}}",
        "  weight_on_bit: {column: WOB}",
        "  bit_depth: {column: BITDEP}",
        "  hole_depth: {column: DEPTH}",
    ]
    if edr.torque_min is not None:
        lines += [
            "  surface_torque_min: {column: TORQUE_MIN}",
            "  surface_torque_max: {column: TORQUE_MAX}",
            "  surface_speed_min: {column: RPM_MIN}",
            "  surface_speed_max: {column: RPM_MAX}",
        ]
    return "\n".join(lines) + "\n"


def write_csv(path: str | Path, edr: Edr, null_every: int = 0) -> Path:
    """A recorder CSV of the log (rpm, ft·lbf, klbf, m; -999.25 every ``null_every`` rows of the torque) and its
    field map beside it (``<name>.yaml``)."""
    path = Path(path)
    nan = np.full(edr.t.size, np.nan)
    cols = [
        edr.t,
        edr.rpm / RPM,
        edr.torque / FT_LBF,
        *(nan if v is None else v / FT_LBF for v in (edr.torque_min, edr.torque_max)),
        *(nan if v is None else v / RPM for v in (edr.rpm_min, edr.rpm_max)),
        edr.wob / KLBF,
        edr.bit_depth,
        edr.hole_depth,
    ]
    body = np.column_stack(cols)
    if null_every:
        body[::null_every, 2] = NULL
    body[~np.isfinite(body)] = NULL
    with open(path, "w") as fh:
        fh.write(",".join(CSV_HEADER) + "\n" + ",".join(CSV_UNITS) + "\n")
        np.savetxt(fh, body, delimiter=",", fmt="%.6g")
    path.with_suffix(".yaml").write_text(field_map(edr))
    return path


WITSML_CURVES = (
    ("TIME", "s", "date time"),
    ("SURF_RPM", "rpm", "double"),
    ("TORQUE_AVG", "kN.m", "double"),
    ("TORQUE_MIN", "kN.m", "double"),
    ("TORQUE_MAX", "kN.m", "double"),
    ("WOB_AVG", "klbf", "double"),
    ("BITDEP", "m", "double"),
    ("DEPTH", "m", "double"),
)
WITSML_MAP = """\
# a WITSML 1.4.1.1 time log of a recorder's 3 s intervals (made by bags.edr_logs): units from logCurveInfo
time: {column: TIME}
signals:
  surface_speed: {column: SURF_RPM, average: %(avg)g}
  surface_torque: {column: TORQUE_AVG, average: %(avg)g}
  surface_torque_min: {column: TORQUE_MIN}
  surface_torque_max: {column: TORQUE_MAX}
  weight_on_bit: {column: WOB_AVG}
  bit_depth: {column: BITDEP}
  hole_depth: {column: DEPTH}
"""


def write_witsml(folder: str | Path, edr: Edr) -> Path:
    """The log as one WITSML 1.4.1.1 file ``log_0001.xml`` (wall-clock index, -999.25 nulls) with its field map
    ``map.yaml`` beside it; a log without MIN/MAX channels gets NULL columns for them."""
    from bags.rig_exports import witsml_header

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    stamps = (np.datetime64(EPOCH_S, "s") + np.round(edr.t * 1e3).astype("timedelta64[ms]")).astype(str)
    nan = np.full(edr.t.size, np.nan)
    body = np.column_stack(
        [
            edr.rpm / RPM,
            edr.torque / 1e3,
            *(nan if v is None else v / 1e3 for v in (edr.torque_min, edr.torque_max)),
            edr.wob / KLBF,
            edr.bit_depth,
            edr.hole_depth,
        ]
    )
    body[~np.isfinite(body)] = NULL
    num = [",".join(r) for r in np.char.mod("%.6g", body)]
    rows = "".join(f"<data>{s}Z,{v}</data>" for s, v in zip(stamps, num, strict=True))
    path = folder / "log_0001.xml"
    head = witsml_header(edr.t.size, stamps[0] + "Z", stamps[-1] + "Z", WITSML_CURVES)
    path.write_text(head + rows + "</logData></log></logs>\n", encoding="utf8")
    (folder / "map.yaml").write_text(WITSML_MAP % {"avg": edr.average})
    return path
