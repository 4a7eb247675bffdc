"""The sweep's tidy table: one row per point, its axis values then its metrics.

Columns: ``point`` (its index in the expansion), every axis by its dotted name (``fault.rotors``
as ``"1+2"``), every metric (units in the names: ``_m``, ``_rad``, ``_s``, ``_n``, ``_n_m``;
``_fraction`` and ``_ratio`` are unitless; ``valid``, ``survived`` and ``complete`` are
booleans), then ``status``, ``reason`` and ``key``. Rows are in the expansion's order and
floats are written as Python's shortest round-trip text, so the same spec gives the same
``sweep.csv`` and ``sweep.json`` byte for byte whatever the workers and the completion order.
Timings and versions stay in the point files, out of the table.
"""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from aero_pin.io import atomic_write_text
from aero_pin.sweep.spec import rotors_text

TABLE_FORMAT = "aero_pin.sweep-table/1"


def _axis_value(name: str, value: Any) -> Any:
    if name == "fault.rotors":
        return rotors_text(value)
    if isinstance(value, list | tuple):
        return " ".join(repr(v) for v in value)
    return value


def table_rows(
    axes: Sequence[str], points: Sequence[tuple[int, Mapping[str, Any], Mapping[str, Any]]]
) -> tuple[list[str], list[dict[str, Any]]]:
    """``(columns, rows)`` from ``[(index, values, record)]`` in point order."""
    metric_columns: dict[str, None] = {}
    for _, _, record in points:
        for name in record.get("metrics", {}):
            metric_columns.setdefault(name, None)
    columns = ["point", *axes, *metric_columns, "status", "reason", "key"]
    rows = []
    for index, values, record in points:
        row: dict[str, Any] = {"point": index}
        for name in axes:
            row[name] = _axis_value(name, values.get(name))
        metrics = record.get("metrics", {})
        for name in metric_columns:
            row[name] = metrics.get(name)
        row["status"] = record.get("status")
        row["reason"] = record.get("reason")
        row["key"] = record.get("key")
        rows.append(row)
    return columns, rows


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def csv_text(columns: Sequence[str], rows: Sequence[Mapping[str, Any]]) -> str:
    """The table as CSV (empty cell: null)."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(columns)
    for row in rows:
        writer.writerow([_cell(row[c]) for c in columns])
    return buffer.getvalue()


def write_table(
    folder: str | Path,
    name: str,
    kind: str,
    columns: Sequence[str],
    rows: Sequence[Mapping[str, Any]],
) -> tuple[Path, Path]:
    """Write ``sweep.csv`` and ``sweep.json`` atomically; returns their paths."""
    folder = Path(folder)
    document = {
        "format": TABLE_FORMAT,
        "name": name,
        "kind": kind,
        "columns": list(columns),
        "rows": [dict(r) for r in rows],
    }
    json_path = atomic_write_text(
        folder / "sweep.json", json.dumps(document, indent=1, allow_nan=False) + "\n"
    )
    csv_path = atomic_write_text(folder / "sweep.csv", csv_text(columns, rows))
    return csv_path, json_path


def read_table(path: str | Path) -> dict:
    """A table written by :func:`write_table` (``sweep.json``)."""
    return json.loads(Path(path).read_text(encoding="utf-8"))
