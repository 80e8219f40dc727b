"""The files of a run folder: atomic writes (`atomic_file`, `atomic_write_bytes`: a temporary file
in the same folder, fsync'ed and renamed onto the target, with the umask's permissions), strict JSON
(`write_json`: a non-finite value becomes null, never a NaN token), CSV columns at full precision,
and their plain readers (`read_json`, `read_csv`: the figures' and the notebook's; a resume reads
with the checked readers of taichi_flap.runs.folder)."""
from __future__ import annotations

from contextlib import contextmanager
import csv
import io
import json
import os
from pathlib import Path
import tempfile

import numpy as np


def _file_mode() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


@contextmanager
def atomic_file(path):
    """A binary handle to a temporary file beside `path` that replaces `path` when the block ends
    (flushed and fsync'ed first; a reader sees the old file or the new one, never a part). On an
    error or interruption the temporary file is removed and `path` is left as it was."""
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    folder.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=folder)
    try:
        os.fchmod(fd, _file_mode())
        with os.fdopen(fd, "wb") as handle:
            yield handle
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    try:  # make the rename itself durable (POSIX; not possible everywhere)
        dir_fd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(dir_fd)
        finally:
            os.close(dir_fd)
    except OSError:
        pass


def atomic_write_bytes(path, data: bytes):
    with atomic_file(path) as handle:
        handle.write(data)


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
    writer of a summary reports why in its `undefined` entry (taichi_flap.runs.validity)."""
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
