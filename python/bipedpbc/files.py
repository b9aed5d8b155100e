"""Files written whole or not at all, and the manifest that says a run directory is complete.

Every file goes to a temporary name in the same directory and is renamed into place (atomic on
POSIX), so an interrupted or failed write (a full disk, Ctrl-C) leaves the old file, not a
truncated one. A run directory gets manifest.json last: what was produced, by which version and
with which settings; a directory without one, or with files the manifest does not list, is from
an interrupted run."""
from __future__ import annotations

import json
import math
import os
import threading
from contextlib import contextmanager
from pathlib import Path
from typing import Callable, Dict, Iterable, Iterator, Optional, Union

PathLike = Union[str, Path]


@contextmanager
def atomic_path(path: PathLike) -> Iterator[Path]:
    """A temporary path beside `path` to write to; renamed over `path` when the block succeeds,
    removed when it fails."""
    path = Path(path)
    if "\0" in str(path):
        raise ValueError(f"path contains a NUL byte: {str(path)!r}")
    if path.exists() and not path.is_file() and not path.is_dir():  # a device or pipe: in place
        yield path
        return
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}{path.suffix}")
    try:
        yield tmp
        with open(tmp, "rb+") as f:  # what was written reaches the disk before the rename
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    _recorded(path)


def write_text(path: PathLike, text: str) -> Path:
    with atomic_path(path) as tmp:
        tmp.write_text(text)
    return Path(path)


def write_with(path: PathLike, write: Callable[[Path], None]) -> Path:
    """Calls write(temporary path) and moves the result to `path`."""
    with atomic_path(path) as tmp:
        write(tmp)
    return Path(path)


def strict(value):
    """`value` with every NaN and infinity replaced by None (JSON's null), numpy scalars and arrays
    as plain numbers and lists: what json.dumps(..., allow_nan=False) accepts. docs/files.md: a
    null number means 'not measured' (no step was taken, the run fell before it)."""
    if isinstance(value, dict):
        return {str(k): strict(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [strict(v) for v in value]
    if hasattr(value, "tolist"):  # numpy arrays and scalars
        return strict(value.tolist())
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    return value


def json_text(value, indent: int = 2) -> str:
    """Strict JSON (no NaN, no Infinity) of `value`, with a final newline."""
    return json.dumps(strict(value), indent=indent, allow_nan=False) + "\n"


class RunFolder:
    """What run_folder() yields: the settings the manifest will carry (a run may add to them) and
    the files written so far."""

    def __init__(self, out: Path, settings: Optional[Dict], command: str):
        self.out, self.settings, self.command = out, dict(settings or {}), command
        self.written: set = set()


# Set by the `bipedpbc` command's Ctrl-C handler (bipedpbc_command.py): a library on the way may
# swallow the KeyboardInterrupt (Dask's start-up can), so a run checks this before it writes its
# manifest, and reproduce before each stage.
INTERRUPTED = threading.Event()


def stop_if_interrupted() -> None:
    if INTERRUPTED.is_set():
        raise KeyboardInterrupt


_RUNS: list = []  # the run folders being written, innermost last (any thread's writes)
_RUNS_LOCK = threading.Lock()


def _recorded(path: Path) -> None:
    resolved = path.resolve()
    with _RUNS_LOCK:
        for run in _RUNS:
            if resolved.is_relative_to(run.root):
                run.written.add(resolved)


@contextmanager
def run_folder(out_dir: PathLike, settings: Optional[Dict] = None, command: str = "") -> Iterator[RunFolder]:
    """A run's output folder, with one rule for every command: manifest.json goes at once (the
    folder is incomplete while the run writes), and is written again only when the block ends
    normally, last, listing exactly the files written in the block (through this module) under
    the folder, with the version and settings. A block for a folder whose run is already open
    (simulate's files inside its command's run) adds to that run's manifest, not one of its own.
    Runs are the process's, not a thread's: any thread's write under an open folder is listed."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    root = out.resolve()
    with _RUNS_LOCK:  # one look-up and append: two threads opening one folder make one run
        outer = next((r for r in _RUNS if r.root == root), None)
        if outer is None:
            run = RunFolder(out, settings, command)
            run.root = root
            _RUNS.append(run)
    if outer is not None:
        yield outer
        return
    (out / "manifest.json").unlink(missing_ok=True)
    try:
        yield run
    finally:
        with _RUNS_LOCK:
            _RUNS.remove(run)
    stop_if_interrupted()
    _write_manifest(out, run.written, run.settings, run.command)


def _write_manifest(out: Path, files: Iterable[Path], settings: Dict, command: str) -> Path:
    from . import __version__

    root = out.resolve()
    listed = sorted({Path(f).resolve().relative_to(root).as_posix() for f in files} - {"manifest.json"})
    return write_text(out / "manifest.json", json.dumps(
        {"bipedpbc": __version__, "command": command, "complete": True, "files": listed, "settings": settings},
        indent=2, allow_nan=False) + "\n")
