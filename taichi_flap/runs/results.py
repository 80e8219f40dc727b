"""Run folders: atomic writing and reading of summary.json, history CSV files and arrays."""
from __future__ import annotations

import csv
import io
import json

import numpy as np

from .folder import atomic_write_bytes  # noqa: F401 (re-exported: the writers' one atomic write)


def _jsonable(x):
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    if isinstance(x, np.generic):
        return _jsonable(x.item())
    if isinstance(x, float) and not np.isfinite(x):
        return None
    return x


def write_json(path, obj):
    """Strict JSON: a value that is not finite is written as null (and never as a NaN token); the
    writer of a summary reports why in its `undefined` entry (taichi_flap.validity)."""
    atomic_write_bytes(path, (json.dumps(_jsonable(obj), indent=2, allow_nan=False) + "\n").encode("utf-8"))


def read_json(path):
    with open(path, encoding="utf-8") as fh:
        return json.load(fh)


def write_csv(path, columns: dict):
    """Columns of equal length -> CSV with a header row (full float precision)."""
    names = list(columns)
    n = len(next(iter(columns.values()))) if columns else 0
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(names)
    cols = [np.asarray(columns[k]) for k in names]
    for i in range(n):
        w.writerow([repr(float(c[i])) if np.issubdtype(c.dtype, np.floating) else c[i] for c in cols])
    atomic_write_bytes(path, buf.getvalue().encode("utf-8"))


def read_csv(path) -> dict:
    with open(path, encoding="utf-8") as fh:
        rows = list(csv.reader(fh))
    header, body = rows[0], rows[1:]
    out = {}
    for j, name in enumerate(header):
        vals = [r[j] for r in body]
        try:
            out[name] = np.array([float(v) for v in vals])
        except ValueError:
            out[name] = np.array(vals)
    return out
