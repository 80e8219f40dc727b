"""Run folders that cannot mix, escape or silently hold broken files.

- `claim(folder)`: the one gate a run passes before it writes a folder. It refuses a path that
  cannot be a folder (a file, a device such as /dev/null, a path below a file, /proc/x, no write
  permission) with one line; locks the folder for this process (`.lock`, an advisory `flock`
  that the kernel drops when the process dies, even by kill -9), so that a second run into the
  same folder stops at once instead of mixing its files in; removes the `.*.tmp` files an
  interrupted atomic write left behind; and decides what happens to a folder that already holds
  something:
  * a resume (`resume=True`) continues what is there (the caller checks that it is its run);
  * a new run into a non-empty folder is **refused**, unless `replace=True` (`--replace`), which
    first deletes the old run's files (only in a folder that holds a taichi_flap run, i.e. has a
    run.json), so the folder never holds two runs' files side by side.
  A claim nested in another claim of the same process (an optimisation's `optimum/`, a sweep's
  condition folders) does not lock again; a nested claim of the very same folder does nothing.
- the run's record (`write_record`, `run.json`) and the files it resumes from read back with a
  one-line `RunFolderError` naming the file when they are missing, empty, truncated or corrupt
  (`read_strict_json`; the checkpoint: taichi_flap.runs.checkpoint). The writes themselves are
  atomic (taichi_flap.runs.files).
- `sigterm_as_interrupt()`: SIGTERM (a batch scheduler's stop) takes the Ctrl-C path: the last
  completed iteration is checkpointed and `--resume` continues it.
"""
from __future__ import annotations

from contextlib import contextmanager
import fcntl
import hashlib
import json
import os
from pathlib import Path
import shutil
import signal

from ..case.strict_yaml import one_line
from .files import write_json

LOCK_NAME = ".lock"
RECORD_NAME = "run.json"
_HELD = {}  # resolved folder -> lock file descriptor, the folders this process has claimed


class RunFolderError(ValueError):
    """A run folder that cannot be used as asked: `str(err)` is one line naming the path."""

    def __init__(self, path, message):
        self.path = str(path)
        super().__init__(one_line(f"{path}: {message}"))


# ---------------------------------------------------------------------------------------------
# Claiming a folder
@contextmanager
def claim(folder, *, resume=False, replace=False):
    """Make `folder` this process's run folder for the duration of the block (see the module)."""
    folder = Path(folder)
    resolved = folder.resolve()
    if resolved in _HELD:  # the same folder, claimed further out in this process
        yield folder
        return
    nested = any(held in resolved.parents for held in _HELD)
    _prepare(folder, create=not resume)
    fd = None if nested else _lock(folder)
    _HELD[resolved] = fd  # (None: nested, the folder further out holds the lock)
    try:
        if fd is not None:
            remove_stale_temporaries(folder)
        if not resume:
            _make_room(folder, replace)
        yield folder
    finally:
        del _HELD[resolved]
        if fd is not None:
            os.close(fd)


def _prepare(folder: Path, create: bool):
    if folder.exists() or folder.is_symlink():
        if not folder.is_dir():
            raise RunFolderError(folder, "not a folder (a file or device is there); choose another --out")
    elif not create:
        raise RunFolderError(folder, "no such run folder to resume")
    else:
        try:
            folder.mkdir(parents=True)
        except OSError as exc:
            raise RunFolderError(folder, f"cannot create the run folder ({exc.strerror or exc})") from None
    if not os.access(folder, os.W_OK | os.X_OK):
        raise RunFolderError(folder, "the run folder is not writable")


def _lock(folder: Path) -> int:
    path = folder / LOCK_NAME
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
    except OSError as exc:
        raise RunFolderError(folder, f"cannot create its lock file ({exc.strerror or exc})") from None
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        holder = os.pread(fd, 64, 0).decode("ascii", "replace").strip() or "unknown"
        os.close(fd)
        raise RunFolderError(folder, f"another run (process {holder}) is writing this folder; wait for it "
                                     "to finish or choose another --out") from None
    os.ftruncate(fd, 0)
    os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
    return fd


def _make_room(folder: Path, replace: bool):
    entries = [p for p in folder.iterdir() if p.name != LOCK_NAME]
    if not entries:
        return
    if not replace:
        record = read_strict_json(folder / RECORD_NAME) if (folder / RECORD_NAME).is_file() else {}
        what = f" (case {record.get('case', '?')})" if record else " (other files)"
        resumable = "continue it with --resume, " if record.get("kind") in ("optimisation", "sweep", "multistart") else ""
        raise RunFolderError(folder, f"already holds a run{what}: {resumable}replace it with --replace, or "
                                     "choose another --out")
    if not (folder / RECORD_NAME).is_file():
        raise RunFolderError(folder, "holds files that are not a taichi_flap run (no run.json); refusing to "
                                     "delete them: choose another --out")
    clear(folder)


def clear(folder):
    """Delete everything in a claimed run folder except its lock."""
    for p in Path(folder).iterdir():
        if p.name == LOCK_NAME:
            continue
        if p.is_dir() and not p.is_symlink():
            shutil.rmtree(p)
        else:
            p.unlink()


def remove_stale_temporaries(folder) -> list:
    """Delete the `.<name>.XXXX.tmp` files an interrupted atomic write left (the folder is claimed,
    so no other writer is at work in it)."""
    removed = []
    for p in Path(folder).rglob(".*.tmp"):
        if p.is_file() and not p.is_symlink():
            p.unlink()
            removed.append(p)
    return removed


def write_record(folder, case, kind):
    """run.json: which case and settings the folder holds (the fingerprint of `fingerprint`)."""

    write_json(Path(folder) / RECORD_NAME, {"fingerprint": fingerprint(case), "case_file": case.path,
                                             "case": case.name, "kind": kind})


def fingerprint(case) -> str:
    """The case and its settings (its mapping as read, less `engine`: how it runs does not change
    what it computes)."""
    raw = dict(case.raw)
    raw.pop("engine", None)
    return hashlib.sha256(json.dumps(raw, sort_keys=True, default=str).encode()).hexdigest()[:16]


def default_folder(root, name) -> Path:
    """root/name, refused if it would not lie directly in root (names are checked on loading too)."""
    root = Path(root)
    out = root / name
    if out.resolve().parent != root.resolve() or name in ("", ".", ".."):
        raise RunFolderError(out, f"the case name {name!r} does not stay inside {root}/")
    return out


# ---------------------------------------------------------------------------------------------
# Reading back what a run left
def corrupt(path, what, exc=None):
    detail = f" ({one_line(exc, 160)})" if exc is not None and str(exc) else ""
    return RunFolderError(path, f"{what} is corrupt, truncated or empty{detail}; start afresh with --replace")


def read_strict_json(path) -> dict:
    """A JSON object written by a run, strictly (no NaN/Infinity), or a RunFolderError naming it."""
    path = Path(path)

    def refuse(token):
        raise ValueError(f"non-standard token {token}")

    try:
        data = json.loads(path.read_text(encoding="utf-8"), parse_constant=refuse)
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise corrupt(path, path.name, exc) from None
    if not isinstance(data, dict):
        raise corrupt(path, path.name, "not a JSON object")
    return data


# ---------------------------------------------------------------------------------------------
@contextmanager
def sigterm_as_interrupt():
    """SIGTERM raises KeyboardInterrupt in the main thread while the block runs (so a scheduler's
    stop checkpoints like Ctrl-C); yields a dict whose 'signal' is set when it happened."""
    seen = {"signal": None}

    def handler(signum, frame):
        seen["signal"] = signum
        raise KeyboardInterrupt

    try:
        previous = signal.signal(signal.SIGTERM, handler)
    except ValueError:  # not the main thread: leave the signal alone
        yield seen
        return
    try:
        yield seen
    finally:
        signal.signal(signal.SIGTERM, previous)
