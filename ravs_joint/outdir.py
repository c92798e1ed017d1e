"""The output folder of a command: made only once the command's input is checked, and removed
again if the command is refused afterwards (a :class:`~ravs_joint.errors.RavsError` while it
writes), so that bad input leaves no empty or half-written folder behind. A folder that existed
before the command is never removed."""

from __future__ import annotations

import shutil
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

from .config import shown_path
from .errors import ConfigError, RavsError


def first_missing(path: Path) -> Path | None:
    """The outermost folder of ``path`` (``path`` itself or one of its parents) that does not
    exist yet: what ``mkdir(parents=True)`` would create first; None if ``path`` exists."""
    missing = None
    for p in (path, *path.parents):
        if p.exists():
            break
        missing = p
    return missing


def _remove(created: Path | None) -> None:
    if created is not None:
        shutil.rmtree(created, ignore_errors=True)


@contextmanager
def output_folder(path: str | Path, option: str = "--out") -> Iterator[Path]:
    """Create the folder ``path`` for the block and check that it can be written; if the block is
    refused (a RavsError), remove what this created and let the error through.

    Raises:
        ConfigError: the folder cannot be created or written (named by ``option``).
    """
    out = Path(path)
    try:
        created = first_missing(out)
    except OSError as exc:   # a name too long, a folder without permission
        raise ConfigError(f"{option} {shown_path(out)}: cannot write there ({exc.strerror or exc})") from None
    try:
        out.mkdir(parents=True, exist_ok=True)
        (out / ".write-test").touch()
        (out / ".write-test").unlink()
    except OSError as exc:
        _remove(created)
        raise ConfigError(f"{option} {shown_path(out)}: cannot write there ({exc.strerror or exc})") from None
    try:
        yield out
    except RavsError:
        _remove(created)
        raise
