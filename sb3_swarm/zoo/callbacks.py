"""Callbacks of the swarm launcher: validation NATU against greedy, atomic checkpoints, progress."""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback, EventCallback

from sb3_swarm.envs.config import SwarmConfig
from sb3_swarm.envs.world import SwarmWorld
from sb3_swarm.evaluation import HELD_OUT_FIRST_SEED, VALIDATION_FIRST_SEED, ModelPolicy
from sb3_swarm.evaluation.evaluate import run_episode, scenario_bounds
from sb3_swarm.evaluation.progress import Progress
from sb3_swarm.heuristics import GreedyPolicy, LocalAuctionPolicy
from sb3_swarm.storage.files import atomic_save, atomic_save_model
from sb3_swarm.storage.runs import EVALUATIONS_FILE


class _NormalizedModelPolicy(ModelPolicy):
    """A model trained behind ``VecNormalize``: observations are normalised before acting."""

    def __init__(self, model: Any, metadata: dict[str, Any], vec_normalize: Any) -> None:
        super().__init__(model, metadata)
        self.vec_normalize = vec_normalize

    def act(self, world: SwarmWorld, obs: np.ndarray | None) -> np.ndarray:
        return super().act(world, self.vec_normalize.normalize_obs(obs))


class SwarmEvalCallback(EventCallback):
    """Validation of the model being trained, in the paper's terms (docs/design.md §6).

    Every ``eval_freq`` timesteps (robot transitions, as SB3 counts ``num_timesteps``; the
    swarm VecEnv advances ``num_envs`` of them per call, so the callback fires every
    ``eval_freq // num_envs`` calls) the model acts deterministically on a fixed set of
    validation scenarios (seeds ``first_seed ... first_seed + n_scenarios - 1``, from 90000,
    never the held-out ones from 100000). It logs ``eval/natu``, ``eval/natu_std``,
    ``eval/utility``, ``eval/natc``, ``eval/bound_rate``, the greedy baseline's
    ``eval/natu_greedy`` and the judge's, local_auction's, ``eval/natu_local_auction`` (same
    information as a learned policy, no messages) to the SB3 logger (so to tensorboard), keeps
    every evaluation in ``log_path/evaluations.npz`` and saves ``best_model.zip`` (atomically)
    whenever the mean NATU improves. The model is validated once more when training ends (unless it just was),
    so a ``best_model.zip`` always exists.

    Parameters
    ----------
    config
        The scale to validate at (the training env's :class:`SwarmConfig`).
    eval_freq
        Timesteps between evaluations (<= 0: never).
    n_scenarios, first_seed
        The validation scenarios.
    best_model_save_path, log_path
        Folders of ``best_model.zip`` and ``evaluations.npz`` (``None``: not written).
    callback_on_new_best
        Called when the NATU improves (as SB3's ``EvalCallback``).
    resume
        Continue ``evaluations.npz`` (and its best NATU) if it exists, keeping the entries
        up to the model's current timestep.
    verbose
        1: print each evaluation.
    """

    def __init__(self, config: SwarmConfig, eval_freq: int = 10_000, n_scenarios: int = 5,
                 first_seed: int = VALIDATION_FIRST_SEED, best_model_save_path: str | None = None,
                 log_path: str | None = None, callback_on_new_best: BaseCallback | None = None,
                 resume: bool = False, verbose: int = 1) -> None:
        super().__init__(callback_on_new_best, verbose=verbose)
        if not isinstance(config, SwarmConfig):
            raise ValueError(f"config={config!r}: must be a SwarmConfig")
        if not isinstance(n_scenarios, (int, np.integer)) or n_scenarios < 1:
            raise ValueError(f"n_scenarios={n_scenarios!r}: must be an integer >= 1")
        last = int(first_seed) + int(n_scenarios) - 1
        if first_seed < VALIDATION_FIRST_SEED or last >= HELD_OUT_FIRST_SEED:
            raise ValueError(
                f"validation seeds {first_seed}..{last} must lie in "
                f"[{VALIDATION_FIRST_SEED}, {HELD_OUT_FIRST_SEED}): seeds from "
                f"{HELD_OUT_FIRST_SEED} are the held-out test scenarios")
        self.config = config
        self.eval_freq = int(eval_freq)
        self.seeds = [int(first_seed) + k for k in range(int(n_scenarios))]
        self.best_model_save_path = best_model_save_path
        self.log_path = log_path
        self.resume = resume
        self.best_natu = -np.inf
        self.last_natu = -np.inf
        self.evaluations: dict[str, list[float]] = {
            "timesteps": [], "natu": [], "natu_std": [], "utility": [], "natc": [],
            "bound_rate": [], "natu_greedy": [], "utility_greedy": [], "natu_local_auction": []}
        self._bounds: np.ndarray | None = None
        self._baselines: dict[str, float] | None = None
        self._next_eval = 0
        self._world: SwarmWorld | None = None

    # ------------------------------------------------------------------ set-up
    def _init_callback(self) -> None:
        for folder in (self.best_model_save_path, self.log_path):
            if folder is not None:
                os.makedirs(folder, exist_ok=True)
        if self.resume and self.log_path is not None:
            self._load_evaluations()
        step = max(self.eval_freq, 1)
        self._next_eval = (self._timesteps() // step + 1) * step

    def _timesteps(self) -> int:
        return int(self.model.num_timesteps) if self.model is not None else 0

    def _load_evaluations(self) -> None:
        path = Path(self.log_path) / EVALUATIONS_FILE
        if not path.is_file():
            return
        with np.load(path) as data:
            keep = data["timesteps"] <= self._timesteps()
            for key in self.evaluations:  # a key that older runs did not record: NaN
                values = data[key][keep] if key in data else np.full(int(keep.sum()), np.nan)
                self.evaluations[key] = [float(v) for v in values]
        if self.evaluations["natu"]:
            self.best_natu = max(self.evaluations["natu"])
            self.last_natu = self.evaluations["natu"][-1]

    def _baseline(self) -> None:
        """U*, greedy's and local_auction's results on the validation scenarios, computed once."""
        self._world = SwarmWorld(self.config)
        self._bounds = scenario_bounds(self.config, self.seeds)
        self._baselines = {}
        for name, policy in (("greedy", GreedyPolicy("paper")), ("local_auction", LocalAuctionPolicy())):
            results = [run_episode(policy, self._world, seed) for seed in self.seeds]
            utility = np.array([r["utility"] for r in results])
            self._baselines[f"natu_{name}"] = float(np.nanmean(self._natu(utility)))
            self._baselines[f"utility_{name}"] = float(utility.mean())

    def _natu(self, utility: np.ndarray) -> np.ndarray:
        bounds = self._bounds
        return np.where(bounds > 0, utility / np.where(bounds > 0, bounds, 1.0), np.nan)

    def _policy(self) -> ModelPolicy:
        metadata = getattr(self.model, "swarm_metadata", None)
        if metadata is None:
            raise ValueError("the model has no swarm_metadata: set it with "
                             "sb3_swarm.storage.metadata.make_metadata before training")
        vec_normalize = self.model.get_vec_normalize_env()
        if vec_normalize is not None:
            return _NormalizedModelPolicy(self.model, metadata, vec_normalize)
        return ModelPolicy(self.model, metadata)

    # ------------------------------------------------------------------ evaluation
    def evaluate(self) -> dict[str, float]:
        """Run the validation scenarios now; log, record and maybe save the best model."""
        if self._bounds is None:
            self._baseline()
        policy = self._policy()
        was_training = self.model.policy.training
        self.model.policy.set_training_mode(False)
        try:
            results = [run_episode(policy, self._world, seed) for seed in self.seeds]
        finally:
            self.model.policy.set_training_mode(was_training)
        utility = np.array([r["utility"] for r in results])
        natu = self._natu(utility)
        stats = {
            "natu": float(np.nanmean(natu)), "natu_std": float(np.nanstd(natu)),
            "utility": float(utility.mean()),
            "natc": float(np.mean([r["natc"] for r in results])),
            "bound_rate": float(np.mean([r["bound_rate"] for r in results])),
            **{key: self._baselines[key] for key in ("natu_greedy", "utility_greedy",
                                                     "natu_local_auction")},
        }
        self.last_natu = stats["natu"]
        for key, value in stats.items():
            self.evaluations[key].append(value)
        self.evaluations["timesteps"].append(float(self._timesteps()))
        for key in ("natu", "natu_std", "utility", "natc", "bound_rate", "natu_greedy",
                    "natu_local_auction"):
            self.logger.record(f"eval/{key}", stats[key])
        self.logger.record("time/total_timesteps", self._timesteps(), exclude="tensorboard")
        if self.verbose >= 1:
            print(f"Eval num_timesteps={self._timesteps()}: NATU={stats['natu']:.3f} "
                  f"+/- {stats['natu_std']:.3f} (greedy {stats['natu_greedy']:.3f}, local_auction "
                  f"{stats['natu_local_auction']:.3f}), "
                  f"utility={stats['utility']:.2f}")
        if self.log_path is not None:
            self._save_evaluations()
        if stats["natu"] > self.best_natu:
            self.best_natu = stats["natu"]
            if self.best_model_save_path is not None:
                atomic_save_model(self.model, Path(self.best_model_save_path) / "best_model.zip")
                if self.verbose >= 1:
                    print("New best NATU: saved best_model.zip")
            if self.callback is not None:
                self.callback.on_step()
        self.logger.dump(self._timesteps())
        return stats

    def _save_evaluations(self) -> None:
        arrays = {key: np.asarray(values) for key, values in self.evaluations.items()}

        def write(tmp: str) -> None:
            with open(tmp, "wb") as handle:
                np.savez(handle, **arrays)

        atomic_save(write, Path(self.log_path) / EVALUATIONS_FILE)

    def _on_step(self) -> bool:
        if self.eval_freq > 0 and self._timesteps() >= self._next_eval:
            self.evaluate()
            self._next_eval = (self._timesteps() // self.eval_freq + 1) * self.eval_freq
        return True

    def _on_training_start(self) -> None:
        """Validate a model pre-trained (by imitation or evolution strategies) before RL
        changes it, so that ``best_model.zip`` can be the pre-trained policy itself."""
        pretrained = getattr(self.model, "imitation_history", None) or \
            getattr(self.model, "evolution_history", None)
        if self.eval_freq > 0 and pretrained and not self.evaluations["timesteps"]:
            self.evaluate()

    def _on_training_end(self) -> None:
        """Validate the final model too (unless that was just done): a run shorter than
        ``eval_freq`` still gets its ``best_model.zip``."""
        done = self.evaluations["timesteps"]
        if self.eval_freq > 0 and (not done or done[-1] < self._timesteps()):
            self.evaluate()


class TrialSwarmEvalCallback(SwarmEvalCallback):
    """:class:`SwarmEvalCallback` that reports each validation NATU to an Optuna trial and
    stops training when the trial's pruner says so."""

    def __init__(self, trial: Any, config: SwarmConfig, **kwargs: Any) -> None:
        super().__init__(config, **kwargs)
        self.trial = trial
        self.eval_idx = 0
        self.is_pruned = False

    def _on_step(self) -> bool:
        if self.eval_freq > 0 and self._timesteps() >= self._next_eval:
            self.evaluate()
            self._next_eval = (self._timesteps() // self.eval_freq + 1) * self.eval_freq
            self.eval_idx += 1
            self.trial.report(self.last_natu, self.eval_idx)
            if self.trial.should_prune():
                self.is_pruned = True
                return False
        return True

    def _on_training_end(self) -> None:
        if not self.is_pruned:
            super()._on_training_end()


class SwarmCheckpointCallback(BaseCallback):
    """Call ``save(model)`` every ``save_freq`` timesteps (robot transitions).

    ``save`` is expected to write an atomic checkpoint (:func:`write_checkpoint`).
    """

    def __init__(self, save_freq: int, save: Callable[[Any], Path], verbose: int = 1) -> None:
        super().__init__(verbose=verbose)
        if save_freq <= 0:
            raise ValueError(f"save_freq={save_freq!r}: must be > 0")
        self.save_freq = int(save_freq)
        self.save = save
        self._next_save = 0

    def _init_callback(self) -> None:
        self._next_save = (self.model.num_timesteps // self.save_freq + 1) * self.save_freq

    def _on_step(self) -> bool:
        if self.model.num_timesteps >= self._next_save:
            path = self.save(self.model)
            if self.verbose >= 1:
                print(f"Saved checkpoint at {self.model.num_timesteps} timesteps: {path}")
            self._next_save = (self.model.num_timesteps // self.save_freq + 1) * self.save_freq
        return True


class TrainingProgressCallback(BaseCallback):
    """Training progress in timesteps: a bar on a terminal, plain lines in a log or a notebook
    (:class:`~sb3_swarm.evaluation.progress.Progress`), with the latest validation NATU.

    Parameters
    ----------
    eval_callback
        Where the validation NATU comes from (``None``: not shown).
    bar
        ``True`` / ``False`` force a bar / plain lines; ``None``: a bar only on a terminal.
    """

    def __init__(self, eval_callback: SwarmEvalCallback | None = None, bar: bool | None = None) -> None:
        super().__init__()
        self.eval_callback = eval_callback
        self.bar = bar
        self.progress: Progress | None = None
        self._seen = 0

    def _on_training_start(self) -> None:
        total = int(self.locals["total_timesteps"]) - int(self.model.num_timesteps)
        self.progress = Progress(total, "[train] timesteps", unit="timestep", bar=self.bar)
        self._seen = int(self.model.num_timesteps)

    def _note(self) -> str | None:
        evaluations = self.eval_callback.evaluations if self.eval_callback is not None else None
        if not evaluations or not evaluations["natu"]:
            return None
        return (f"validation NATU {evaluations['natu'][-1]:.3f} "
                f"(greedy {evaluations['natu_greedy'][-1]:.3f}, "
                f"local_auction {evaluations['natu_local_auction'][-1]:.3f})")

    def _on_step(self) -> bool:
        now = int(self.model.num_timesteps)
        self.progress.update(now - self._seen, self._note())
        self._seen = now
        return True

    def _on_training_end(self) -> None:
        if self.progress is not None:
            self.progress.close()


def evolution_logging(model: Any, resume: bool) -> Callable[[dict], None]:
    """Give ``model`` the logger its ``learn`` would make (stdout, tensorboard: the same run) and
    return an ``on_iteration`` hook that records each row of the evolution's history there
    (``evolution/base``, ``evolution/natu_N60-M10``, ..., at step = iteration)."""
    from stable_baselines3.common.utils import configure_logger

    logger = configure_logger(model.verbose, model.tensorboard_log, model.algo_name.upper(),
                              reset_num_timesteps=not resume)
    model.set_logger(logger)

    def record(row: dict) -> None:
        for key, value in row.items():
            if key != "iteration":
                logger.record(f"evolution/{key.replace(' ', '_')}", value)
        logger.dump(step=row["iteration"])

    return record
