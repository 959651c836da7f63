"""estimates.parquet: every sample's estimate as a columnar table, for long logs (file adapter).

The columns of estimates.csv in SI whatever ``--units`` says (``time_s`` from the log start,
``surface_speed_rad_s``, ``bit_speed_est_rad_s``, ``torque_on_bit_est_nm``, the truth or the
measured bit speed where the log has them), full float64 precision, plus ``t_ns`` (the log's own
stamp, int64 ns, as results.mcap stamps its messages) and ``flag`` (the CSV's: empty where
estimated, else why not, with a null estimate). One row group per chunk of the log, written as
the analysis goes (memory bounded by the chunk); zstd-compressed. Reads with pyarrow, pandas,
polars or DuckDB (``SELECT * FROM 'estimates.parquet'``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from drillstring_observer.core.analysis import Part
from drillstring_observer.io.outputs.estimates_csv import FLAGS, EstimatesCsv
from drillstring_observer.io.outputs.files import cannot_write
from drillstring_observer.io.units import SI

# zstd level 1, dictionary encoding for the flag only (the float columns do not repeat: trying them
# doubled the write time for a larger file); the estimates of an hour in ~0.15 s
LEVEL = 1


class EstimatesParquet:
    """estimates.parquet, every sample, a row group per chunk."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.cols = EstimatesCsv(path, SI)  # its columns, never its file
        self.writer = None

    def add(self, part: Part, names: tuple[str, ...]) -> None:
        import pyarrow as pa

        sig = part.signals
        if self.cols.t0 is None:
            self.cols.t0 = float(sig.t[0]) if sig.t_ns.size else 0.0
        cols = self.cols._columns(part, names)
        code = part.reason.astype(np.int64) if part.reason is not None else np.full(sig.t_ns.size, len(FLAGS) - 1)
        arrays = {"t_ns": pa.array(sig.t_ns, pa.int64())}
        arrays.update((k, pa.array(np.asarray(v, dtype=float), from_pandas=True)) for k, v in cols.items())
        arrays["flag"] = pa.DictionaryArray.from_arrays(pa.array(code.astype(np.int32)), pa.array(FLAGS.tolist()))
        table = pa.table(arrays)
        try:
            if self.writer is None:
                import pyarrow.parquet as pq

                self.writer = pq.ParquetWriter(
                    self.path, table.schema, compression="zstd", compression_level=LEVEL, use_dictionary=["flag"]
                )
            self.writer.write_table(table)
        except OSError as err:
            raise cannot_write(self.path, err) from None

    def close(self) -> None:
        if self.writer is not None:
            try:
                self.writer.close()
            except OSError as err:
                raise cannot_write(self.path, err) from None

    def abort(self) -> None:
        """A pass abandoned part-way: let go of the file (a partial pass is not a table)."""
        if self.writer is not None:
            try:
                self.writer.close()
            except OSError:
                pass
