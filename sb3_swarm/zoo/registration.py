"""This project's algorithms in rl_zoo3, and the keys a zoo yaml entry may hold.

rl_zoo3 has no plug-in hook for algorithms: its launcher looks them up in ``rl_zoo3.ALGOS``
and its Optuna tuner in ``rl_zoo3.hyperparams_opt.HYPERPARAMS_SAMPLER``.
:func:`register_with_zoo` puts every entry of :data:`sb3_swarm.algorithms.ALGORITHMS` there.
"""

from __future__ import annotations

import inspect
from typing import Any

from sb3_swarm.algorithms import ALGORITHMS


def _identity(params: dict[str, Any]) -> dict[str, Any]:
    return dict(params)


def register_with_zoo() -> None:
    """Put every registered algorithm into rl_zoo3's tables (idempotent)."""
    import rl_zoo3
    from rl_zoo3.hyperparams_opt import HYPERPARAMS_CONVERTER, HYPERPARAMS_SAMPLER

    for name, entry in ALGORITHMS.items():
        rl_zoo3.ALGOS[name] = entry.cls
        if entry.sampler is not None:
            HYPERPARAMS_SAMPLER[name] = entry.sampler
            HYPERPARAMS_CONVERTER[name] = _identity


#: Keys of a zoo yaml entry that the zoo itself consumes (not passed to the algorithm).
ZOO_KEYS = frozenset({
    "n_timesteps", "n_envs", "policy", "policy_kwargs", "env_kwargs", "normalize", "env_wrapper",
    "vec_env_wrapper", "callback", "frame_stack", "monitor_kwargs", "noise_type", "noise_std",
    "replay_buffer_class", "replay_buffer_kwargs", "imitation", "evolution",
})
#: Constructor arguments that the launcher sets itself.
LAUNCHER_KEYS = frozenset({"env", "tensorboard_log", "seed", "verbose", "device", "_init_setup_model"})


def hyperparameter_keys(cls: type) -> set[str]:
    """The keys a yaml entry for ``cls`` may hold."""
    names = set()
    for klass in inspect.getmro(cls):
        init = klass.__dict__.get("__init__")
        if init is None:
            continue
        parameters = inspect.signature(init).parameters
        names |= {n for n, p in parameters.items()
                  if n != "self" and p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)}
        if not any(p.kind == p.VAR_KEYWORD for p in parameters.values()):
            break
    return (names | ZOO_KEYS) - LAUNCHER_KEYS
