"""Atomic file replacement: every result, model, checkpoint and video file goes through here.

A file is written to a hidden sibling (same folder, so ``os.replace`` is atomic) and moved into
place only once complete: a crash or Ctrl-C leaves the old file or none, never half of one.
"""

from __future__ import annotations

import os
import shutil
import tempfile
import uuid
from collections.abc import Callable
from pathlib import Path
from typing import Any


def usual_mode(path: str | Path) -> None:
    """Give ``path`` the mode a plain ``open`` would (``mkstemp`` makes files 0600)."""
    mask = os.umask(0)
    os.umask(mask)
    os.chmod(path, 0o666 & ~mask)


def temporary_sibling(path: str | Path, suffix: str = ".tmp") -> Path:
    """A new hidden file beside ``path`` (created empty, the usual mode) to write into."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.parent / f".{path.name}.{os.getpid()}-{uuid.uuid4().hex[:8]}{suffix}"
    tmp.touch(exist_ok=False)
    return tmp


def move_into_place(tmp: str | Path, path: str | Path) -> Path:
    """Replace ``path`` by the complete file (or folder) ``tmp`` in one step."""
    os.replace(tmp, path)
    return Path(path)


def atomic_save(save: Callable[[str], Any], path: str | Path) -> Path:
    """Call ``save(tmp_path)`` and move the file it wrote to ``path`` atomically."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        save(tmp)
        usual_mode(tmp)
        return move_into_place(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def atomic_write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically (no newline translation, as csv wants)."""
    def save(tmp: str) -> None:
        with open(tmp, "w", newline="") as handle:
            handle.write(text)

    return atomic_save(save, path)


def atomic_copy(source: str | Path, target: str | Path) -> Path:
    """Copy ``source`` to ``target`` atomically."""
    return atomic_save(lambda tmp: shutil.copyfile(source, tmp), target)


def atomic_save_model(model: Any, path: str | Path) -> Path:
    """``model.save`` to ``path`` (``.zip`` added as SB3 does) atomically."""
    path = Path(path)
    if path.suffix != ".zip":
        path = path.with_name(path.name + ".zip")
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.{uuid.uuid4().hex[:8]}.tmp.zip")
    try:
        model.save(tmp)
        return move_into_place(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def replace_folder(build: Callable[[Path], None], dest: str | Path) -> Path:
    """Fill a hidden sibling folder with ``build(folder)``, then swap it in for ``dest``."""
    dest = Path(dest)
    building = dest.with_name(f".{dest.name}.{os.getpid()}.tmp")
    shutil.rmtree(building, ignore_errors=True)
    building.mkdir(parents=True)
    try:
        build(building)
    except BaseException:
        shutil.rmtree(building, ignore_errors=True)
        raise
    old = dest.with_name(f".{dest.name}.{os.getpid()}.old")
    if dest.exists():
        move_into_place(dest, old)
    move_into_place(building, dest)
    shutil.rmtree(old, ignore_errors=True)
    return dest


def fsync_dir(path: str | Path) -> None:
    """Flush a folder's entries to disk (best effort: some filesystems refuse)."""
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)
