"""The swarm metadata every model zip of this project carries (docs/design.md §4)."""

from __future__ import annotations

import json
import zipfile
from pathlib import Path
from typing import Any

from sb3_swarm.envs.config import OBSERVATION_FIELDS, SwarmConfig
from sb3_swarm.envs.layout import LAYOUT_TASK_FEATURES, layouts_of_size, observation_size
from sb3_swarm.errors import SwarmError

METADATA_KEY = "swarm_metadata"


class ModelMismatchError(SwarmError, ValueError):
    """A model does not fit the env it is given; the message says what differs."""


def make_metadata(algo: str, config: SwarmConfig) -> dict[str, Any]:
    """The metadata of a model of ``algo`` trained on ``config``."""
    return {
        "algo": algo,
        "obs_layout_version": config.obs_layout,
        "reward_mode": config.reward_mode,
        "trained_n_robots": config.n_robots,
        "trained_n_tasks": config.n_tasks,
        **{name: getattr(config, name) for name in OBSERVATION_FIELDS},
    }


def read_metadata(path: str | Path) -> dict[str, Any] | None:
    """The swarm metadata stored in an SB3 zip, ``None`` for a plain SB3 zip.

    Raises ``FileNotFoundError`` for a missing file and ``ValueError`` for a file that is
    not an SB3 zip.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"model file not found: {path}")
    try:
        with zipfile.ZipFile(path) as archive:
            data = json.loads(archive.read("data"))
    except (zipfile.BadZipFile, KeyError, json.JSONDecodeError, UnicodeDecodeError) as error:
        raise ValueError(f"{path} is not a Stable-Baselines3 model zip ({error})") from None
    meta = data.get(METADATA_KEY)
    return meta if isinstance(meta, dict) else None


def check_compatible(metadata: dict[str, Any], config: SwarmConfig) -> None:
    """Raise :class:`ModelMismatchError` if a model with ``metadata`` cannot run on ``config``."""
    problems = []
    if layout_of(metadata) != config.obs_layout:
        problems.append(f"observation layout: model {layout_of(metadata)!r}, "
                        f"env {config.obs_layout!r}")
    for name in OBSERVATION_FIELDS:
        if name != "obs_layout" and name in metadata and metadata[name] != getattr(config, name):
            problems.append(f"{name}: model {metadata[name]!r}, env {getattr(config, name)!r}")
    if problems:
        raise ModelMismatchError("model does not fit this env: " + "; ".join(problems))


def layout_of(metadata: dict[str, Any]) -> str:
    """The observation layout a model was trained with (zips before v2 say ``v1``)."""
    return metadata.get("obs_layout_version", "v1")


def check_model_file(path: str | Path, config: SwarmConfig) -> None:
    """Refuse (:class:`ModelMismatchError`) a saved model that does not fit ``config``.

    ``path`` may omit ``.zip``, as in SB3's ``load``; a plain SB3 zip passes unchecked.
    """
    path = str(path)
    metadata = read_metadata(path if path.endswith(".zip") else f"{path}.zip")
    if metadata is not None:
        check_compatible(metadata, config)


def config_for_model(metadata: dict[str, Any], config: SwarmConfig) -> SwarmConfig:
    """``config`` with the model's observation fields, so that its scenarios stay the same.

    Raises :class:`ModelMismatchError` if the scale cannot be represented (more tasks than
    the model's ``max_tasks``).
    """
    max_tasks = metadata.get("max_tasks", config.max_tasks)
    if config.n_tasks > max_tasks:
        raise ModelMismatchError(
            f"model sees at most max_tasks={max_tasks} tasks; the env has n_tasks={config.n_tasks}")
    fields = {name: metadata[name] for name in OBSERVATION_FIELDS
              if name in metadata and name != "obs_layout"}
    return config.replace(**fields, obs_layout=layout_of(metadata))


def preset_configs(metadata: dict[str, Any], presets: list[str] | tuple[str, ...]) -> list[SwarmConfig]:
    """The worlds of ``presets`` (``"N60-M10"``, ...) with the model's observation fields and
    reward mode (:func:`config_for_model`)."""
    from sb3_swarm.envs.config import make_config

    dynamics = {key: metadata[key] for key in ("reward_mode",) if key in metadata}
    return [config_for_model(metadata, make_config(preset=preset, **dynamics)) for preset in presets]


def infer_metadata(observation_size_: int, action_space: Any, config: SwarmConfig,
                   algo: str) -> dict[str, Any]:
    """Metadata for a plain SB3 model from its spaces (max_tasks and alpha recovered)."""
    if hasattr(action_space, "n"):
        action_type, max_tasks = "discrete", int(action_space.n)
    else:
        action_type, max_tasks = "continuous", int(action_space.shape[0])
    fits = layouts_of_size(observation_size_, max_tasks=max_tasks)
    if not fits:
        raise ModelMismatchError(
            f"model observations of size {observation_size_} fit no swarm layout "
            f"({', '.join(LAYOUT_TASK_FEATURES)}) with max_tasks={max_tasks}")
    layout, alpha = fits[0].version, fits[0].alpha  # the newest layout the size fits
    meta = make_metadata(algo, config.replace(max_tasks=max(max_tasks, config.n_tasks),
                                              alpha=alpha, action_type=action_type,
                                              obs_layout=layout))
    meta["max_tasks"] = max_tasks
    probe = None
    if config.n_tasks <= max_tasks:
        probe = config.replace(max_tasks=max_tasks, alpha=alpha, obs_layout=layout)
    if probe is not None and observation_size(probe) != observation_size_:
        raise ModelMismatchError("inconsistent observation size")
    return meta
