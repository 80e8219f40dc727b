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
import errno
import fcntl
import hashlib
import json
import os
from pathlib import Path
import re
import shutil
import signal
import stat
import tempfile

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
def claim(folder, *, resume=False, replace=False, inside_study=False):
    """Make `folder` this process's run folder for the duration of the block (see the module)."""
    folder = Path(folder)
    resolved = folder.resolve()
    if resolved in _HELD:  # the same folder, claimed further out in this process
        yield folder
        return
    if not inside_study:
        _refuse_inside_a_running_run(folder, resolved)
    _prepare(folder, create=not resume)
    fd = _lock(folder)  # nested folders too: another process may not take <run>/optimum/ meanwhile
    _HELD[resolved] = fd
    try:
        remove_stale_temporaries(folder)
        if not resume:
            _make_room(folder, replace)
        yield folder
    finally:
        del _HELD[resolved]
        os.close(fd)


def _refuse_inside_a_running_run(folder: Path, resolved: Path):
    """A folder inside a run folder that another process is writing (its `.lock` held) is refused:
    that run owns everything below it. (The workers of a study claim their task folders with
    inside_study=True: the study's own process holds the folder further out.)"""
    for parent in resolved.parents:
        if parent in _HELD:  # this process's own run further out (checked when it was claimed)
            break
        holder = _held_by_another(parent / LOCK_NAME)
        if holder is not None:
            raise RunFolderError(folder, f"lies inside {parent}, which another run (process {holder}) is "
                                         "writing; wait for it to finish or choose another --out")


def _held_by_another(path: Path):
    """The process id written in the lock file `path` where another process holds it, else None."""
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW | os.O_CLOEXEC | os.O_NONBLOCK)
    except OSError:
        return None
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            return None
        try:
            fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except OSError:
            return os.pread(fd, 64, 0).decode("ascii", "replace").strip() or "unknown"
        fcntl.flock(fd, fcntl.LOCK_UN)
        return None
    finally:
        os.close(fd)


def _prepare(folder: Path, create: bool):
    try:
        _prepare_folder(folder, create)
    except OSError as exc:  # a name too long (ENAMETOOLONG), a loop of links, an I/O error
        raise RunFolderError(folder, f"cannot use this path ({exc.strerror or exc})") from None


def _prepare_folder(folder: Path, create: bool):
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
    try:  # never through a symbolic link: its target would be truncated (O_NOFOLLOW: ELOOP)
        fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_CLOEXEC | os.O_NONBLOCK, 0o666)
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise RunFolderError(path, "the lock file is a symbolic link; refusing to follow it (remove it, "
                                       "or choose another --out)") from None
        raise RunFolderError(folder, f"cannot create its lock file ({exc.strerror or exc})") from None
    if not stat.S_ISREG(os.fstat(fd).st_mode):
        os.close(fd)
        raise RunFolderError(path, "the lock file is not a regular file; refusing to use it (remove it, "
                                   "or choose another --out)")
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
    read_record(folder)  # a run.json the package wrote (its marker and fields), else refused naming it
    clear(folder)


# What a run writes (docs/OUTPUTS.md): the only names `clear` deletes.
RUN_FILES = frozenset({RECORD_NAME, "summary.json", "time_history.csv", "spanwise.npz", "iteration_history.csv",
                       "checkpoint.npz", "sweep.csv", "multistart.csv", "task.json", "progress.log"})
FIGURE_SUFFIXES = (".png", ".pdf", ".svg", ".gif")
_RUN_SUBFOLDER = re.compile(r"optimum|seed_\d+|[VP]_[-+0-9.a-z]+")  # an optimum, a seed, a condition
_TEMPORARY = re.compile(r"\.(?P<name>.+)\.[^./]+\.tmp")  # atomic_file's .<name>.XXXXXXXX.tmp


def foreign_entries(folder) -> list:
    """The paths in `folder` (a run folder) that no run writes: user files, which are never deleted."""
    found = []
    for p in sorted(Path(folder).iterdir()):
        if p.name == LOCK_NAME and not p.is_symlink():
            continue
        if p.is_symlink():
            found.append(p)
        elif p.is_dir() and p.name == "figures":
            found += [f for f in sorted(p.iterdir()) if f.is_symlink() or not f.is_file()
                      or f.suffix not in FIGURE_SUFFIXES]
        elif p.is_dir() and _RUN_SUBFOLDER.fullmatch(p.name):
            found += foreign_entries(p)
        elif not (p.is_file() and (p.name in RUN_FILES or _is_temporary(p.name))):
            found.append(p)
    return found


def _is_temporary(name) -> bool:
    m = _TEMPORARY.fullmatch(name)
    return bool(m) and (m["name"] in RUN_FILES or m["name"].endswith(FIGURE_SUFFIXES))


def clear(folder):
    """Delete the files a run wrote in a claimed run folder, except its lock; refused (nothing
    deleted) where the folder holds anything else (`foreign_entries`: a user's files stay)."""
    foreign = foreign_entries(folder)
    if foreign:
        names = ", ".join(str(p.relative_to(folder)) for p in foreign[:3]) + (" ..." if len(foreign) > 3 else "")
        raise RunFolderError(folder, f"holds files that no taichi_flap run writes ({names}); refusing to delete "
                                     "them: move them away or choose another --out")
    for p in Path(folder).iterdir():
        if p.name == LOCK_NAME:
            continue
        try:
            if p.is_dir() and not p.is_symlink():
                shutil.rmtree(p)
            else:
                p.unlink()
        except OSError as exc:
            raise RunFolderError(exc.filename or p, f"cannot delete the old run's file ({exc.strerror or exc})") from None


def remove_stale_temporaries(folder) -> list:
    """Delete the `.<name>.XXXX.tmp` files an interrupted atomic write left (the folder is claimed,
    so no other writer is at work in it)."""
    removed = []
    for p in Path(folder).rglob(".*.tmp"):  # only the names atomic_file gives (a user's .mine.tmp stays)
        if p.is_file() and not p.is_symlink() and _is_temporary(p.name):
            p.unlink()
            removed.append(p)
    return removed


def write_record(folder, case, kind):
    """run.json: which case and settings the folder holds (the fingerprint of `fingerprint`)."""

    from .. import __version__

    write_json(Path(folder) / RECORD_NAME, {"package": PACKAGE, "version": __version__, "kind": kind,
                                             "fingerprint": fingerprint(case), "resume_fingerprint": resume_fingerprint(case),
                                             "precision": case.engine.precision, "case_file": case.path,
                                             "case": case.name})


PACKAGE = "taichi_flap"  # run.json's marker: the folder is a run of this package
KINDS = ("evaluation", "optimisation", "sweep", "multistart")
_RECORD_FIELDS = {"package": str, "version": str, "kind": str, "fingerprint": str, "resume_fingerprint": str,
                  "precision": str, "case_file": (str, type(None)), "case": str}


def read_record(folder) -> dict:
    """run.json of a run folder, strictly: a JSON object with the package's marker and every field
    of `write_record`, of the right type; else a one-line RunFolderError naming the file and what it
    holds."""
    path = Path(folder) / RECORD_NAME
    if not path.is_file() or path.is_symlink():
        raise RunFolderError(path, "no run.json (or not a regular file): not a taichi_flap run folder; refusing to "
                                   "use it: choose another --out")
    record = read_strict_json(path)
    if record.get("package") != PACKAGE:
        keys = ", ".join(sorted(map(str, record))[:6]) or "no keys"
        raise RunFolderError(path, f"not written by taichi_flap (no 'package: {PACKAGE}' marker; it holds "
                                   f"{keys}); refusing to use or delete this folder: choose another --out")
    for key, kind in _RECORD_FIELDS.items():
        if not isinstance(record.get(key), kind) or (key != "case_file" and not record[key]):
            raise corrupt(path, path.name, f"its field {key!r} is missing or not a string")
    if record["kind"] not in KINDS:
        raise corrupt(path, path.name, f"its kind {record['kind']!r} is none of {', '.join(KINDS)}")
    return record


def check_resume(folder, case, kind) -> dict:
    """The record of the run in `folder`, which `--resume` may continue with `case` as a run of
    `kind` only where it is that kind of run, of this case and settings (the fingerprint; a sweep:
    the same up to its sweep values, so that values may be added) and the same precision; else a
    one-line RunFolderError saying what the folder holds."""
    record = read_record(folder)
    path = Path(folder) / RECORD_NAME
    what = f"{'an' if record['kind'][0] in 'aeiou' else 'a'} {record['kind']} run of case {record['case']!r} ({record['case_file']})"
    if record["kind"] != kind:
        raise RunFolderError(path, f"holds {what}, not {'an' if kind[0] in 'aeiou' else 'a'} {kind} run; "
                                   "refusing to resume it as one")
    same = record["resume_fingerprint"] == resume_fingerprint(case) if kind == "sweep" \
        else record["fingerprint"] == fingerprint(case)
    if not same:
        raise RunFolderError(path, f"holds {what}, another case or settings than {case.path or case.name}; "
                                   "refusing to resume")
    if record["precision"] != case.engine.precision:
        raise RunFolderError(path, f"holds a run computed in {record['precision']}, the case asks for "
                                   f"{case.engine.precision}; refusing to mix them in one run (set "
                                   f"engine.precision: {record['precision']} or start afresh with --replace)")
    return record


def fingerprint(case) -> str:
    """The case and its settings (its mapping as read, less `engine`: how it runs does not change
    what it computes)."""
    raw = dict(case.raw)
    raw.pop("engine", None)
    return hashlib.sha256(json.dumps(raw, sort_keys=True, default=str).encode()).hexdigest()[:16]


def resume_fingerprint(case) -> str:
    """The fingerprint less the values of a sweep (its key kept): what a sweep's --resume compares,
    so that values may be added to a sweep and the finished conditions kept."""
    raw = {k: v for k, v in case.raw.items() if k != "engine"}
    if isinstance(raw.get("sweep"), dict):
        raw["sweep"] = sorted(map(str, raw["sweep"]))
    return hashlib.sha256(json.dumps(raw, sort_keys=True, default=str).encode()).hexdigest()[:16]


def check_output_file(path, flag="--json") -> Path:
    """An output file's path checked before the work that fills it starts: not a folder or device,
    in an existing folder where a file can be created (a temporary one is made and removed: /proc,
    a read-only or full file system fail here); a one-line RunFolderError naming the path."""
    p = Path(path)
    try:
        if p.is_dir():
            raise RunFolderError(p, f"{flag}: is a folder; give a file's path")
        if (p.exists() or p.is_symlink()) and not p.is_file():
            raise RunFolderError(p, f"{flag}: not a regular file (a device or a dangling link)")
        folder = p.parent if str(p.parent) else Path(".")
        if not folder.is_dir():
            raise RunFolderError(p, f"{flag}: no folder {folder} to write it in")
        fd, tmp = tempfile.mkstemp(prefix=f".{p.name[:200]}.", suffix=".tmp", dir=folder)
        os.close(fd)
        os.unlink(tmp)
    except OSError as exc:
        raise RunFolderError(p, f"{flag}: cannot write here ({exc.strerror or exc})") from None
    return p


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
