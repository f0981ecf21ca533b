"""Atomic training checkpoints: model, replay buffer and a manifest, for ``--resume``.

Layout inside a run folder::

    checkpoints/
      LATEST                      name of the newest complete checkpoint (written last)
      step-000012000-1a2b3c4d/
        model.zip
        replay_buffer.pkl         off-policy algorithms only
        vecnormalize.pkl          with ``normalize`` only
        checkpoint.json           algo, env, timesteps, hyperparameters, file checksums

A checkpoint is written into a hidden temporary folder, renamed into place, and only
then named in ``LATEST`` (through a temporary file and ``os.replace``), so a crash at
any moment leaves ``LATEST`` naming a complete checkpoint. Older ones are removed after.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import uuid
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sb3_swarm.errors import SwarmError
from sb3_swarm.storage.files import atomic_write_text, fsync_dir, move_into_place, uninterrupted

CHECKPOINTS = "checkpoints"
LATEST = "LATEST"
MANIFEST = "checkpoint.json"
MODEL = "model.zip"
REPLAY_BUFFER = "replay_buffer.pkl"
VECNORMALIZE = "vecnormalize.pkl"
FORMAT = 1


class CheckpointError(SwarmError, ValueError):
    """A checkpoint is missing, corrupt or does not fit the run; the message says which."""


@dataclass(frozen=True)
class Checkpoint:
    """A verified checkpoint folder and its manifest."""

    path: Path
    manifest: dict[str, Any]

    @property
    def run_dir(self) -> Path:
        """The run folder the checkpoint belongs to."""
        return self.path.parent.parent

    @property
    def model_path(self) -> Path:
        return self.path / MODEL

    def file(self, name: str) -> Path | None:
        """Path of a stored file, ``None`` if the checkpoint has none of that name."""
        return self.path / name if name in self.manifest["files"] else None


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def write_checkpoint(run_dir: str | Path, model: Any, manifest: dict[str, Any],
                     keep: int = 1) -> Path:
    """Write a checkpoint of ``model`` into ``run_dir/checkpoints`` and make it the latest.

    ``manifest`` holds what the run needs to continue (algo, env, hyperparameters, ...);
    ``num_timesteps``, the file checksums and the format are added here.
    """
    root = Path(run_dir) / CHECKPOINTS
    root.mkdir(parents=True, exist_ok=True)
    name = f"step-{model.num_timesteps:09d}-{uuid.uuid4().hex[:8]}"
    tmp = root / f".tmp-{name}"
    tmp.mkdir()
    try:
        with uninterrupted():  # a checkpoint is written whole before Ctrl-C acts
            model.save(tmp / MODEL)
            if getattr(model, "replay_buffer", None) is not None and hasattr(model, "save_replay_buffer"):
                model.save_replay_buffer(tmp / REPLAY_BUFFER)
            vec_normalize = model.get_vec_normalize_env() if hasattr(model, "get_vec_normalize_env") else None
            if vec_normalize is not None:
                vec_normalize.save(str(tmp / VECNORMALIZE))
            files = {}
            for file in sorted(tmp.iterdir()):
                files[file.name] = {"sha256": _sha256(file), "bytes": file.stat().st_size}
                with open(file, "rb") as handle:
                    os.fsync(handle.fileno())
            full = {**manifest, "format": FORMAT, "num_timesteps": int(model.num_timesteps),
                    "files": files}
            atomic_write_text(tmp / MANIFEST, json.dumps(full, indent=2, sort_keys=True, default=str))
            fsync_dir(tmp)
            final = root / name
            move_into_place(tmp, final)
            fsync_dir(root)
            atomic_write_text(root / LATEST, name + "\n")
            fsync_dir(root)
            _prune(root, keep=max(keep, 1), latest=name)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return final


def _prune(root: Path, keep: int, latest: str) -> None:
    complete = sorted(p for p in root.iterdir() if p.is_dir() and p.name.startswith("step-"))
    old = [p for p in complete if p.name != latest]
    for path in old[: max(len(old) - (keep - 1), 0)]:
        shutil.rmtree(path, ignore_errors=True)
    for path in root.iterdir():  # leftovers of an interrupted write
        if path.is_dir() and path.name.startswith(".tmp-"):
            shutil.rmtree(path, ignore_errors=True)


def find_checkpoint(path: str | Path) -> Path:
    """The checkpoint folder named by ``path``: a run folder, its ``checkpoints`` folder
    (both through ``LATEST``), or one checkpoint folder."""
    path = Path(path)
    if not path.exists():
        raise CheckpointError(f"no checkpoint at {path}: the folder does not exist")
    if (path / MANIFEST).is_file():
        return path
    for root in (path / CHECKPOINTS, path):
        latest = root / LATEST
        if latest.is_file():
            name = latest.read_text().strip()
            if not name or "/" in name or name.startswith("."):
                raise CheckpointError(f"corrupt checkpoint index {latest}: {name!r}")
            if not (root / name).is_dir():
                raise CheckpointError(f"corrupt checkpoint: {latest} names {name}, which is missing")
            return root / name
    raise CheckpointError(f"no checkpoint in {path} (expected {CHECKPOINTS}/{LATEST} or {MANIFEST}; "
                          f"checkpoints are written on Ctrl-C and with --save-freq)")


def read_checkpoint(path: str | Path) -> Checkpoint:
    """Find, read and verify a checkpoint (manifest present, every file intact)."""
    folder = find_checkpoint(path)
    manifest_path = folder / MANIFEST
    if not manifest_path.is_file():
        raise CheckpointError(f"corrupt checkpoint {folder}: {MANIFEST} is missing")
    try:
        manifest = json.loads(manifest_path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as error:
        raise CheckpointError(f"corrupt checkpoint {folder}: {MANIFEST} is not valid JSON "
                              f"({error})") from None
    required = ("format", "algo", "env", "num_timesteps", "files", "hyperparams")
    if not isinstance(manifest, dict) or any(key not in manifest for key in required):
        raise CheckpointError(f"corrupt checkpoint {folder}: {MANIFEST} lacks one of {required}")
    if manifest["format"] != FORMAT:
        raise CheckpointError(f"checkpoint {folder} has format {manifest['format']!r}; "
                              f"this version reads format {FORMAT}")
    files = manifest["files"]
    if MODEL not in files:
        raise CheckpointError(f"corrupt checkpoint {folder}: no {MODEL} listed")
    for name, info in files.items():
        file = folder / name
        if not file.is_file():
            raise CheckpointError(f"corrupt checkpoint {folder}: {name} is missing")
        if file.stat().st_size != info.get("bytes") or _sha256(file) != info.get("sha256"):
            raise CheckpointError(f"corrupt checkpoint {folder}: {name} does not match its "
                                  f"checksum (truncated or modified)")
    return Checkpoint(folder, manifest)
