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


def write_manifest(out_dir: PathLike, files: Iterable[PathLike], settings: Optional[Dict] = None,
                   command: str = "") -> Path:
    """out_dir/manifest.json, written last: the files of the run (relative to out_dir), the
    version and the settings that made them."""
    from . import __version__

    out = Path(out_dir)
    listed = sorted(Path(f).resolve().relative_to(out.resolve()).as_posix() for f in files)
    return write_text(out / "manifest.json", json.dumps(
        {"bipedpbc": __version__, "command": command, "complete": True, "files": listed, "settings": settings or {}},
        indent=2, allow_nan=False) + "\n")
