"""Atomic file output: write to a temporary file in the target folder, then rename.

An interrupted run never leaves half a file: the target is either the old file or
the complete new one (os.replace is atomic on POSIX within one file system).
"""
from __future__ import annotations

import contextlib
import json
import math
import os
import re
import tempfile
from pathlib import Path


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


FILE_MODE = 0o666 & ~_umask()  # what open() would give a new file (mkstemp gives 0600)


@contextlib.contextmanager
def atomic_path(path, suffix: str | None = None):
    """Yield a temporary path beside `path`; flush it to disk and rename it onto `path`
    on success, with the permissions a plainly written file gets.

    `suffix` keeps the extension for writers that infer the format from it
    (matplotlib, meshio). On an exception the temporary file is removed.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=suffix or path.suffix, dir=path.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        fd = os.open(tmp, os.O_RDONLY)
        try:
            os.fsync(fd)  # the data is on disk before the name points at it
        finally:
            os.close(fd)
        os.chmod(tmp, FILE_MODE)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.remove(tmp)
        raise


# atomic_path's temporary names: "." + target name + "." + mkstemp's 8 characters + suffix
_TEMPORARY = re.compile(r"^\.(?P<name>.+)\.[A-Za-z0-9_]{8}(?P<suffix>\.[^.]*)?$")


def remove_temporaries(folder) -> int:
    """Remove the temporary files that writes into `folder` left when the process was
    killed before their rename (a file `.NAME.XXXXXXXX.SUFFIX` with NAME ending in
    SUFFIX); returns how many. Run at the start of a run that writes there."""
    removed = 0
    for f in Path(folder).glob(".*"):
        m = _TEMPORARY.match(f.name)
        if f.is_file() and m and m["name"].endswith(m["suffix"] or ""):
            f.unlink(missing_ok=True)
            removed += 1
    return removed


def write_text(path, text: str) -> Path:
    with atomic_path(path) as tmp:
        tmp.write_text(text)
    return Path(path)


def plain_json(obj):
    """obj with every non-finite float (NaN, inf: a quantity that could not be measured)
    as None, so that json.dumps writes valid JSON (null, never a bare NaN)."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: plain_json(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [plain_json(v) for v in obj]
    return obj


def dumps(obj, **kw) -> str:
    """json.dumps of plain_json(obj): valid JSON, non-finite numbers as null."""
    return json.dumps(plain_json(obj), allow_nan=False, **kw)


def write_json(path, obj) -> Path:
    return write_text(path, dumps(obj, indent=2, sort_keys=True) + "\n")


def save_figure(fig, path, **kwargs) -> Path:
    """Save a matplotlib figure atomically."""
    with atomic_path(path) as tmp:
        fig.savefig(tmp, **kwargs)
    return Path(path)


def write_mesh(path, mesh) -> Path:
    """Write a meshio.Mesh atomically (format from the extension of `path`)."""
    import meshio

    with atomic_path(path) as tmp:
        meshio.write(tmp, mesh)  # the temporary name keeps the extension
    return Path(path)
