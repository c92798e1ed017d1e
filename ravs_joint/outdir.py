"""The output folder of a command: made only once the command's input is checked, and removed
again if the command is refused afterwards (a :class:`~ravs_joint.errors.RavsError` while it
writes), so that bad input leaves no empty or half-written folder behind. A folder that existed
before the command is never removed: the files the command writes are (an earlier run's before
the command writes, so that the folder never mixes two runs; its own if it is refused), and no
other file in it is touched.

A file is written under a temporary name in its folder (:func:`partial_path`) and moved onto
its name when complete (:func:`replacing`), so that a crash while writing never leaves a
truncated file under the real name.
"""

from __future__ import annotations

import os
import shutil
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator, Sequence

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


def partial_path(path: Path) -> Path:
    """The temporary name ``path`` is written under: hidden, in the same folder, the same suffix
    (``video.mp4`` -> ``.video.partial.mp4``: the suffix picks the format of some writers)."""
    return path.with_name(f".{path.stem}.partial{path.suffix}")


@contextmanager
def replacing(path: Path) -> Iterator[Path]:
    """The temporary path to write ``path`` to in the block; moved onto ``path`` (``os.replace``,
    atomic within a folder) when the block ends, removed if the block fails. A block that wrote
    nothing there moves nothing."""
    tmp = partial_path(path)
    try:
        yield tmp
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    if tmp.exists():
        os.replace(tmp, path)


def remove_files(folder: Path, names: Sequence[str]) -> None:
    """Remove the files ``folder/NAME`` and their temporary names, those that exist."""
    for name in names:
        for p in (folder / name, partial_path(folder / name)):
            if p.is_file() or p.is_symlink():
                p.unlink()


@contextmanager
def output_folder(path: str | Path, option: str = "--out", replaces: Sequence[str] = ()) -> Iterator[Path]:
    """Create the folder ``path`` for the block and check that it can be written; if the block is
    refused (a RavsError), remove what this created and let the error through.

    ``replaces``: the names of the files the command writes in the folder. Those of an earlier
    command are removed before the block, and the block's own if it is refused.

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
        remove_files(out, replaces)
    except OSError as exc:
        raise ConfigError(f"{option} {out}: cannot replace the earlier run's files ({exc.strerror or exc})") from None
    try:
        yield out
    except RavsError:
        if created is not None:
            _remove(created)
        else:
            remove_files(out, replaces)
        raise
