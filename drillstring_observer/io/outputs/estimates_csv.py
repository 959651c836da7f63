"""estimates.csv: every sample of the log with the observer's estimate (file adapter)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from drillstring_observer.core.analysis import Part
from drillstring_observer.core.estimation import SKIP_REASONS
from drillstring_observer.io.outputs.files import open_output
from drillstring_observer.io.units import SI, OutputUnits, is_wall_clock, iso_utc_array

ROWS = 100_000  # rows formatted at a time
NO_OBSERVER = "no_observer"  # the flag of every row when the observer could not run


class EstimatesCsv:
    """estimates.csv, every sample, written chunk by chunk.

    Columns: ``time_s`` (seconds from the log start; in field units a log stamped in
    wall-clock time gets a ``time_utc`` ISO 8601 column first), the surface speed, the
    estimates, the truth or measured bit speed when the log has them, each header with its
    unit suffix, and ``flag``.

    A sample the observer skipped gets an **empty estimate**, not a prediction of the model
    run without its correction: an empty cell cannot be mistaken for a measured state, and
    the ``flag`` says why it is empty: ``nonfinite`` (an input or output NaN/inf),
    ``out_of_range`` (implausible for the rig), ``duplicate`` (a stamp closer than the
    minimum interval to the last one used), ``out_of_order`` (a stamp before the last one
    used, within the gap timeout), or ``no_observer`` (the log does not let the observer
    run). ``flag`` is empty where the sample was estimated. The surface speed of a skipped
    sample is written as read.
    """

    def __init__(self, path: Path, units: OutputUnits = SI) -> None:
        self.path = path
        self.units = units
        self.fh = None
        self.cols: list[str] = []
        self.t0: float | None = None

    def _columns(self, part: Part, names: tuple[str, ...]) -> dict[str, np.ndarray]:
        sig, u = part.signals, self.units
        nan = np.full(sig.t_ns.size, np.nan)
        ks, kt = u.speed_scale, u.torque_scale
        cols = {"time_s": sig.t - self.t0, u.column("surface_speed", "speed"): sig.surface_speed * ks}
        est = part.z is not None
        cols[u.column("bit_speed_est", "speed")] = part.z[:, names.index("bit_speed")] * ks if est else nan
        cols[u.column("torque_on_bit_est", "torque")] = part.z[:, names.index("torque_on_bit")] * kt if est else nan
        if sig.bit_speed_true is not None:
            cols[u.column("bit_speed_true", "speed")] = sig.bit_speed_true * ks
            tob = sig.torque_on_bit_true
            cols[u.column("torque_on_bit_true", "torque")] = tob * kt if tob is not None else nan
        if sig.bit_speed_measured is not None:
            cols[u.column("bit_speed_measured", "speed")] = sig.bit_speed_measured * ks
        return cols

    def add(self, part: Part, names: tuple[str, ...]) -> None:
        sig = part.signals
        if self.t0 is None:
            self.t0 = float(sig.t[0]) if sig.t_ns.size else 0.0
        cols = self._columns(part, names)
        utc = self.units.field and is_wall_clock(self.t0)
        if self.fh is None:
            self.fh = open_output(self.path, "w")
            self.cols = (["time_utc"] if utc else []) + list(cols) + ["flag"]
            self.fh.write(",".join(self.cols) + "\n")
        if part.reason is not None:
            code = part.reason.astype(np.int64)
        else:
            code = np.full(sig.t_ns.size, len(SKIP_REASONS), dtype=np.int64)
        lead = ["%s"] if utc else []  # the ISO 8601 stamp
        row = ",".join(lead + ["%.6f"] + ["%.9g"] * (len(cols) - 1) + ["%s"]) + "\n"
        for lo in range(0, sig.t_ns.size, ROWS):
            hi = min(sig.t_ns.size, lo + ROWS)
            self.fh.write(
                _format_rows(
                    row, [iso_utc_array(sig.t[lo:hi])] if utc else [], [c[lo:hi] for c in cols.values()], code[lo:hi]
                )
            )

    def close(self) -> None:
        if self.fh is not None:
            self.fh.close()

    abort = close  # a pass abandoned part-way: let go of the file


# the flag of each reason code: empty where the sample was estimated (code 0)
FLAGS = np.array([*SKIP_REASONS, NO_OBSERVER], dtype=object)
assert not any("nan" in f for f in FLAGS)  # NaN cells are emptied by replacing "nan" over the text


def _format_rows(row: str, stamps: list[np.ndarray], cols: list[np.ndarray], code: np.ndarray) -> str:
    """Rows of the CSV as text: ``row`` (a ``%`` format of one line) over every row at once,
    one ``%`` of the block's values in row order (the same C formatting as ``np.savetxt``'s
    ``fmt % tuple(row)`` for each row, without its per-row Python), NaN cells emptied."""
    n = code.size
    cells = np.empty((n, len(stamps) + len(cols) + 1), dtype=object)
    for j, c in enumerate(stamps + [np.asarray(c, dtype=float) for c in cols]):
        cells[:, j] = c
    cells[:, -1] = FLAGS[code]
    return ((row * n) % tuple(cells.ravel().tolist())).replace("nan", "")
