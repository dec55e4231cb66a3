"""A fast CSV writer that keeps every digit: cycle.csv in a tenth of pandas' time.

Each float64 is written as the shortest text that reads back to the same 64 bits (Arrow's CSV
writer, double-conversion's shortest round-trip form, as Python's ``repr``); NaN is an empty
field and ±inf ``inf``/``-inf``, as pandas writes them; the header is the column names, quoted
only where CSV needs it, as pandas writes it. ``float(field)`` (or ``pandas.read_csv(...,
float_precision="round_trip")``) gives back the array exactly.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Mapping
from pathlib import Path

import numpy as np

__all__ = ["write_csv"]


def _header(names: list[str]) -> bytes:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(names)
    return buf.getvalue().encode("utf-8")


def write_csv(path: str | Path, columns: Mapping[str, np.ndarray]) -> Path:
    """Write ``columns`` (name → (N,) float or integer array, in order) to ``path``."""
    import pyarrow as pa
    import pyarrow.csv as pacsv

    names = [str(n) for n in columns]
    arrays = []
    for name, values in columns.items():
        values = np.asarray(values)
        if values.ndim != 1 or values.dtype.kind not in "fiu":
            raise ValueError(
                f"column {name!r}: expected a 1-D float or integer array, got "
                f"{values.dtype} with shape {values.shape}"
            )
        arrays.append(pa.array(values, from_pandas=True))  # NaN → null → an empty field
    lengths = {len(a) for a in arrays}
    if len(lengths) > 1:
        raise ValueError(f"columns of different lengths: {sorted(lengths)}")
    table = pa.Table.from_arrays(arrays, names=[f"c{i}" for i in range(len(arrays))])
    sink = pa.BufferOutputStream()
    pacsv.write_csv(table, sink, pacsv.WriteOptions(include_header=False))
    path = Path(path)
    with open(path, "wb") as f:
        f.write(_header(names))
        f.write(memoryview(sink.getvalue()))
    return path
