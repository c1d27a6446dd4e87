"""Path arguments checked before any work starts: one-line errors naming the argument.

``input_file`` and ``input_dir`` must exist and be readable; ``output_dir`` is created with its
parents and must be writable (a probe file is written and removed, so a read-only file system,
a full disk or missing permissions show up before the run, not after it).
"""

from __future__ import annotations

import errno
import os
import tempfile
from pathlib import Path

from nanorheo.core.errors import ConfigError


def _blocking_file(path: Path) -> Path | None:
    """The first existing non-directory among ``path`` and its parents, if any."""
    for p in [path, *path.parents]:
        if p.exists() or p.is_symlink():
            return None if p.is_dir() else p
    return None


def input_file(path: str | Path, field: str) -> Path:
    """An existing, readable regular file."""
    p = Path(path)
    if p.is_dir():
        raise ConfigError(field, str(path), "is a directory, not a file")
    if not p.exists():
        blocker = _blocking_file(p.parent)
        if blocker is not None and blocker != p:
            raise ConfigError(field, str(path), f"{str(blocker)!r} is a file, not a directory")
        raise ConfigError(field, str(path), "file not found")
    if not os.access(p, os.R_OK):
        raise ConfigError(field, str(path), "cannot be read (no read permission)")
    return p


def input_dir(path: str | Path, field: str) -> Path:
    """An existing, readable directory."""
    p = Path(path)
    if not p.exists():
        raise ConfigError(field, str(path), "directory not found")
    if not p.is_dir():
        raise ConfigError(field, str(path), "is a file, not a directory")
    if not os.access(p, os.R_OK | os.X_OK):
        raise ConfigError(field, str(path), "cannot be read (no permission)")
    return p


def output_dir(path: str | Path, field: str) -> Path:
    """A writable directory, created with its parents if missing."""
    p = Path(path)
    blocker = _blocking_file(p)
    if blocker is not None:
        where = "" if blocker == p else f"{str(blocker)!r} "
        raise ConfigError(field, str(path), f"{where}is a file, not a directory")
    try:
        p.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(dir=p, prefix=".nanorheo-probe.")
        os.close(fd)
        os.unlink(probe)
    except OSError as err:
        raise ConfigError(field, str(path), f"cannot be written ({describe(err)})") from None
    return p


def describe(err: OSError) -> str:
    """A short reason for an OS error: 'no space left on device', 'permission denied', ..."""
    if err.errno == errno.ENOSPC:
        return "no space left on device"
    if err.errno in (errno.EACCES, errno.EPERM):
        return "permission denied"
    if err.errno == errno.EROFS:
        return "read-only file system"
    return (err.strerror or type(err).__name__).lower()
