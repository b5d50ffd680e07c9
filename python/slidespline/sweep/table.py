"""The sweep's table: rows -> a pyarrow Table, Parquet read/write, resume.

pyarrow is the ``sweep`` extra (``pip install 'slidespline[sweep]'``, also in ``cluster`` and
``test``): :func:`require_pyarrow` says so when it is missing (docs/sweeps.md says why it is not
a core dependency).
"""

from __future__ import annotations

import json
import os
from pathlib import Path

__all__ = ["FORMAT", "require_pyarrow", "to_table", "read_table", "write_table", "finished_ids"]

FORMAT = "slidespline-sweep-1"
FIRST = ("run_id",)
AFTER_PARAMS = ("status", "diverged", "error")


class MissingDependency(RuntimeError):
    """An optional dependency of the sweep is not installed (the message says what to install)."""


def require_pyarrow():
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        raise MissingDependency(
            "sweeps write Parquet through pyarrow, which is not installed: "
            "pip install 'slidespline[sweep]' (or pip install pyarrow)"
        ) from None
    return pa, pq


def _column(pa, values):
    try:
        return pa.array(values)
    except (pa.ArrowInvalid, pa.ArrowTypeError, TypeError, OverflowError):
        # mixed types (a list "1e-3,abc"): one string column, None stays null
        return pa.array([None if v is None else str(v) for v in values], type=pa.string())


def to_table(rows: list[dict], params: list[str], meta: dict | None = None):
    """Rows (dicts) -> a Table: ``run_id``, the parameters in ``--set`` order, ``status``,
    ``diverged``, ``error``, then every other column in the order rows first have it; a row
    without a column has null there."""
    pa, _ = require_pyarrow()
    names: dict[str, None] = dict.fromkeys((*FIRST, *params, *AFTER_PARAMS))
    for r in rows:
        for k in r:
            if not k.startswith("_"):
                names.setdefault(k, None)
    cols = {k: _column(pa, [r.get(k) for r in rows]) for k in names}
    table = pa.table(cols)
    if meta is not None:
        table = table.replace_schema_metadata({"slidespline": json.dumps(meta)})
    return table


def read_table(path):
    """The sweep table at ``path``; ValueError if it is not one."""
    pa, pq = require_pyarrow()
    try:
        table = pq.read_table(path)
    except (OSError, pa.ArrowException) as e:
        raise ValueError(f"{path}: not a readable Parquet file ({e})") from None
    meta = table.schema.metadata or {}
    try:
        fmt = json.loads(meta.get(b"slidespline", b"{}")).get("format")
    except (ValueError, AttributeError):
        fmt = None
    if fmt != FORMAT or "run_id" not in table.column_names:
        raise ValueError(f"{path}: not a slidespline sweep table (format {FORMAT!r})")
    return table


def finished_ids(table) -> set[str]:
    """Runs a resumed sweep skips: every row but those whose worker was lost."""
    ids = table.column("run_id").to_pylist()
    status = table.column("status").to_pylist()
    return {i for i, s in zip(ids, status) if s != "lost"}


def concat(old, new):
    """``old`` rows (minus those ``new`` runs again) then ``new``, columns unified (nulls where
    a table lacks one)."""
    pa, _ = require_pyarrow()
    import pyarrow.compute as pc

    if old is None or old.num_rows == 0:
        return new
    again = pa.array(new.column("run_id").to_pylist(), type=old.schema.field("run_id").type)
    old = old.filter(pc.invert(pc.is_in(old.column("run_id"), value_set=again)))
    return pa.concat_tables([old.replace_schema_metadata(None), new], promote_options="permissive")


def write_table(table, path) -> Path:
    """Write atomically (a temporary file beside it, then a rename): an interrupted write never
    leaves a half file where a finished one was."""
    _, pq = require_pyarrow()
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        pq.write_table(table, tmp)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path
