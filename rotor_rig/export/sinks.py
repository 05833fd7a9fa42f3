"""Where exported tables go, one writer per format, each fed batches of rows and holding no more than a
batch (or a row group) in memory.

* `CsvSink`, `ParquetSink`: a directory with one file per table (``probes.csv``, ``speed.parquet``, ...),
  the columns as named;
* `NpzSink`, `MatSink`: one file whose arrays (``.npz``) or variables (``.mat``) are ``<table>_<column>``
  (``probes_t_s``, ``probes_disk2_x_m``). A column is spooled to a scratch file while the bag is read, then
  copied in (its length is known only at the end); strings (the events' names and details, few) are held.

Each sink writes into a ``.part`` name and renames it at `close`, so an export cut short leaves no file that
looks complete; `abort` removes what was written.
"""

from __future__ import annotations

import csv
import shutil
import tempfile
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from .matv5 import MatWriter

__all__ = ["CsvSink", "MatSink", "NpzSink", "ParquetSink", "Sink", "open_sink"]

ROW_GROUP = 65536  # Parquet rows per row group (and the batch the writer holds)


class Sink:
    """Batches of rows per table in, files out; see the module docstring."""

    def __init__(self, out: Path) -> None:
        self.out = out
        self.part = out.with_name(out.name + ".part")

    def write(self, table: str, columns: dict[str, np.ndarray]) -> None:  # pragma: no cover - interface
        raise NotImplementedError

    def close(self) -> None:
        """Finish every file and move the result to its name."""
        self._finish()
        if self.out.is_dir():
            shutil.rmtree(self.out)
        elif self.out.exists():
            self.out.unlink()
        self.part.replace(self.out)

    def abort(self) -> None:
        """Remove what was written."""
        if self.part.is_dir():
            shutil.rmtree(self.part, ignore_errors=True)
        else:
            self.part.unlink(missing_ok=True)

    def _finish(self) -> None:
        pass


class CsvSink(Sink):
    """One CSV per table in the directory ``out``: a header row, then numbers as repr (exact round trip)."""

    def __init__(self, out: Path) -> None:
        super().__init__(out)
        self.part.mkdir(parents=True, exist_ok=True)
        self._files: dict[str, Any] = {}

    def write(self, table: str, columns: dict[str, np.ndarray]) -> None:
        f = self._files.get(table)
        if f is None:
            f = self._files[table] = (self.part / f"{table}.csv").open("w", newline="", encoding="utf-8")
            csv.writer(f).writerow(columns)
        cols = [c.tolist() for c in columns.values()]
        csv.writer(f).writerows(zip(*cols, strict=True))

    def _finish(self) -> None:
        for f in self._files.values():
            f.close()

    def abort(self) -> None:
        self._finish()
        super().abort()


class ParquetSink(Sink):
    """One Parquet file per table in the directory ``out``, in row groups of ROW_GROUP rows."""

    def __init__(self, out: Path) -> None:
        super().__init__(out)
        self.part.mkdir(parents=True, exist_ok=True)
        self._writers: dict[str, Any] = {}
        self._pending: dict[str, list[dict[str, np.ndarray]]] = {}

    def write(self, table: str, columns: dict[str, np.ndarray]) -> None:
        batches = self._pending.setdefault(table, [])
        batches.append(columns)
        if sum(len(next(iter(b.values()))) for b in batches) >= ROW_GROUP:
            self._flush(table)

    def _flush(self, table: str) -> None:
        import pyarrow as pa
        import pyarrow.parquet as pq

        batches = self._pending.pop(table, [])
        if not batches:
            return
        names = list(batches[0])
        t = pa.table({n: np.concatenate([b[n] for b in batches]) for n in names})
        w = self._writers.get(table)
        if w is None:
            w = self._writers[table] = pq.ParquetWriter(self.part / f"{table}.parquet", t.schema)
        w.write_table(t)

    def _finish(self) -> None:
        for table in list(self._pending):
            self._flush(table)
        for w in self._writers.values():
            w.close()

    def abort(self) -> None:
        for w in self._writers.values():
            w.close()
        super().abort()


class _Spooled(Sink):
    """Columns spooled to scratch files while the bag is read (numbers) or held (strings)."""

    def __init__(self, out: Path) -> None:
        super().__init__(out)
        self._tmp = Path(tempfile.mkdtemp(prefix="rotor_rig_export_"))
        self._columns: dict[str, tuple[np.dtype, Any]] = {}  # key -> (dtype, open spool file | list of str)

    def write(self, table: str, columns: dict[str, np.ndarray]) -> None:
        for name, values in columns.items():
            key = f"{table}_{name}"
            entry = self._columns.get(key)
            if values.dtype.kind in "OU":
                if entry is None:
                    entry = self._columns[key] = (np.dtype(str), [])
                entry[1].extend(str(v) for v in values)
                continue
            if entry is None:
                entry = self._columns[key] = (values.dtype, (self._tmp / f"{key}.raw").open("wb"))
            np.ascontiguousarray(values, dtype=entry[0].newbyteorder("<")).tofile(entry[1])

    def _spools(self):
        """(key, dtype, spool path or list of strings), the spool files closed."""
        for key, (dtype, sink) in self._columns.items():
            if isinstance(sink, list):
                yield key, dtype, sink
            else:
                sink.close()
                yield key, dtype, Path(sink.name)

    def close(self) -> None:
        try:
            super().close()
        finally:
            shutil.rmtree(self._tmp, ignore_errors=True)

    def abort(self) -> None:
        for _, sink in self._columns.values():
            if not isinstance(sink, list):
                sink.close()
        shutil.rmtree(self._tmp, ignore_errors=True)
        super().abort()


class NpzSink(_Spooled):
    """One ``.npz`` (what `numpy.load` opens), arrays ``<table>_<column>``, stored uncompressed."""

    def _finish(self) -> None:
        with zipfile.ZipFile(self.part, "w", zipfile.ZIP_STORED, allowZip64=True) as z:
            for key, dtype, spool in self._spools():
                with z.open(f"{key}.npy", "w", force_zip64=True) as member:
                    if isinstance(spool, list):
                        np.lib.format.write_array(member, np.array(spool, dtype=str), allow_pickle=False)
                        continue
                    le = dtype.newbyteorder("<")
                    n = spool.stat().st_size // le.itemsize
                    header = {"descr": np.lib.format.dtype_to_descr(le), "fortran_order": False,
                              "shape": (n,)}
                    np.lib.format.write_array_header_2_0(member, header)
                    with spool.open("rb") as src:
                        shutil.copyfileobj(src, member, 1 << 20)


class MatSink(_Spooled):
    """One Level-5 ``.mat`` (`scipy.io.loadmat`, MATLAB's ``load``), variables ``<table>_<column>``: numbers
    (booleans and integers too) as double column vectors, strings as char matrices."""

    def _finish(self) -> None:
        with self.part.open("wb") as f:
            w = MatWriter(f)
            for key, dtype, spool in self._spools():
                if isinstance(spool, list):
                    w.strings(key, spool)
                    continue
                if dtype != np.float64:  # MATLAB users get doubles: convert the spool in pieces
                    as_double = spool.with_suffix(".f8")
                    with spool.open("rb") as src, as_double.open("wb") as dst:
                        step = 1 << 17
                        while raw := src.read(step * dtype.itemsize):
                            np.frombuffer(raw, dtype=dtype.newbyteorder("<")).astype("<f8").tofile(dst)
                    spool = as_double
                w.column(key, spool)


def open_sink(fmt: str, out: Path) -> Sink:
    """The sink of format ``fmt`` (npz, parquet, csv, mat) writing to ``out``."""
    return {"csv": CsvSink, "parquet": ParquetSink, "npz": NpzSink, "mat": MatSink}[fmt](out)
