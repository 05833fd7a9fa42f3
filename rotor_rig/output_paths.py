"""Checks that an output path can be written, run by every command before it starts any work.

A command that computes for a minute and then fails on ``--out /dev/null/x.png`` with a bare ``[Errno 20]``
wastes the minute and does not say which flag was wrong. These checks look at the file system only (they
create nothing) and raise :class:`rotor_rig.errors.ConfigError` naming the flag, so the CLI prints one line
and exits 2.

Examples
--------
>>> try:
...     check_output_file("/dev/null/x.png", "--out")
... except ConfigError as exc:
...     print(exc)
--out = '/dev/null/x.png': a path where a file can be written (/dev/null is not a directory)
"""

from __future__ import annotations

import os
from pathlib import Path

from .errors import ConfigError

__all__ = ["check_output_dir", "check_output_file"]


def _nearest_existing(path: Path) -> Path:
    """``path`` itself or its closest ancestor that exists (``.`` for a relative path with none)."""
    p = path
    while not p.exists() and not p.is_symlink():
        parent = p.parent
        if parent == p:
            break
        p = parent
    return p


def _check_creatable(path: Path, flag: str, what: str) -> None:
    """The missing ``path`` can be created: its nearest existing ancestor is a writable directory."""
    anc = _nearest_existing(path.parent)
    if not anc.is_dir():
        raise ConfigError(flag, str(path), f"a path where {what} can be written ({anc} is not a directory)")
    if not os.access(anc, os.W_OK | os.X_OK):
        raise ConfigError(flag, str(path), f"a path where {what} can be written ({anc} is not writable)")


def check_output_file(path: str | Path, flag: str) -> Path:
    """Check that a file can be written at ``path`` (missing parent directories may be created).

    Parameters
    ----------
    path : str or Path
        The file a command will write.
    flag : str
        The command-line flag (or parameter) that gave it, named in the error.

    Returns
    -------
    Path
        ``path`` as a Path.

    Raises
    ------
    ConfigError
        If ``path`` is an existing directory or special file, lies in an unwritable directory, or below a
        file.
    """
    path = Path(path)
    if path.is_dir():
        raise ConfigError(flag, str(path), "a file path, not an existing directory")
    if path.exists():
        if not path.is_file():
            # Written under a temporary name and renamed, it would replace a device such as /dev/null.
            raise ConfigError(flag, str(path), "a regular file path (this is a device or other special file)")
        # Files are written under a temporary name and renamed: that needs the directory, not the file.
        if not os.access(path.parent, os.W_OK | os.X_OK):
            raise ConfigError(flag, str(path), f"a path where a file can be written ({path.parent} is "
                                               "not writable)")
        return path
    _check_creatable(path, flag, "a file")
    return path


def check_output_dir(path: str | Path, flag: str) -> Path:
    """Check that ``path`` is, or can be created as, a directory the command can write into.

    Parameters
    ----------
    path : str or Path
        The output directory (it need not exist yet).
    flag : str
        The command-line flag that gave it, named in the error.

    Returns
    -------
    Path
        ``path`` as a Path.

    Raises
    ------
    ConfigError
        If ``path`` exists and is not a writable directory, or cannot be created below its nearest
        existing ancestor.
    """
    path = Path(path)
    if path.exists():
        if not path.is_dir():
            raise ConfigError(flag, str(path), "a directory (created if missing), not an existing file")
        if not os.access(path, os.W_OK | os.X_OK):
            raise ConfigError(flag, str(path), "a writable directory")
        return path
    _check_creatable(path, flag, "a directory")
    return path
