"""Atomic file replacement: every result, model, checkpoint and video file goes through here.

A file is written to a hidden sibling (same folder, so ``os.replace`` is atomic) and moved into
place only once complete: a crash leaves the old file or none, never half of one. Ctrl-C and
SIGTERM wait until the file is in place (:func:`uninterrupted`): an interrupt inside
``torch.save`` would otherwise surface as the zip writer's own error and lose the interrupt,
and with it the checkpoint that training writes on Ctrl-C.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import tempfile
import threading
import uuid
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any


@contextlib.contextmanager
def uninterrupted() -> Iterator[None]:
    """Hold Ctrl-C (SIGINT) and SIGTERM until the block is done, then deliver the first one
    received to the handler in place before (off the main thread: nothing is held)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    received: list[int] = []
    previous = {signum: signal.getsignal(signum) for signum in (signal.SIGINT, signal.SIGTERM)}
    for signum in previous:
        signal.signal(signum, lambda number, frame: received.append(number))
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)
        if received:
            signal.raise_signal(received[0])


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


def atomic_save(save: Callable[[str], Any], path: str | Path, suffix: str = ".tmp") -> Path:
    """Call ``save(tmp_path)`` and move the file it wrote to ``path`` atomically (``suffix``: the
    temporary file's, for writers that choose their format by it)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=suffix)
    os.close(fd)
    try:
        with uninterrupted():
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
    return atomic_save(model.save, path, suffix=".tmp.zip")  # SB3 adds .zip to other names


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
