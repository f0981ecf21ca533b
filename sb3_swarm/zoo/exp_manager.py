"""rl_zoo3's ``ExperimentManager`` on the swarm's PettingZoo env (docs/design.md §7, NOTES rl_zoo3).

The zoo reads the yaml, builds schedules, action noise, ``normalize``, ``vec_env_wrapper``,
``callback`` and the Optuna study as usual; this subclass changes what the zoo cannot do
for a non-gymnasium multi-robot env:

- ``create_envs`` builds the SuperSuit swarm VecEnv (``--env N60-M10`` or any
  ``N<robots>-M<tasks>``; the yaml's ``n_envs`` is the number of swarm copies; the
  algorithm's action type);
- evaluation is :class:`~sb3_swarm.zoo.callbacks.SwarmEvalCallback` (validation NATU
  against greedy, ``best_model.zip`` by NATU), and ``eval_freq`` / ``save_freq`` are
  timesteps = robot transitions (the zoo divides them by its ``n_envs``, the number of
  copies; the swarm VecEnv has ``copies * N`` sub-envs);
- its Monitor CSV has one row per swarm episode with the scale as env id
  (:class:`~sb3_swarm.zoo.monitor.SwarmVecMonitor`); ``-P`` shows progress as a bar on a
  terminal and as plain lines in a log;
- checkpoints are atomic and carry the replay buffer; Ctrl-C (or SIGTERM) writes one and
  :meth:`learn` reports it; ``resume`` continues one;
- every saved zip carries ``model.swarm_metadata``;
- the yaml's ``imitation:`` and ``evolution:`` sections run DAgger and evolution strategies
  before ``learn``; a run that evolves keeps the imitated model as ``imitation_model.zip``;
- errors in the yaml are one clear :class:`TrainError`.
"""

from __future__ import annotations

import os
import pickle
import signal
import sys
import zipfile
from collections import OrderedDict
from pathlib import Path
from typing import Any

import optuna
import yaml
from rl_zoo3.exp_manager import ExperimentManager
from rl_zoo3.hyperparams_opt import HYPERPARAMS_SAMPLER
from rl_zoo3.utils import ALGOS, get_callback_list
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.vec_env import VecEnv, VecFrameStack, VecNormalize

from sb3_swarm.algorithms import ALGORITHMS, UnknownAlgorithmError, get_algorithm
from sb3_swarm.common.features_extractor import fit_extractor_to_env
from sb3_swarm.envs.config import ConfigError, SwarmConfig, make_config, parse_preset
from sb3_swarm.envs.vec_env import make_swarm_vec_env
from sb3_swarm.errors import SwarmError
from sb3_swarm.imitation.dagger import check_imitation_settings, imitate
from sb3_swarm.imitation.evolution import check_evolution_settings, evolve_model
from sb3_swarm.storage.checkpoint import (
    REPLAY_BUFFER,
    VECNORMALIZE,
    Checkpoint,
    CheckpointError,
    write_checkpoint,
)
from sb3_swarm.storage.files import atomic_save, atomic_save_model
from sb3_swarm.storage.metadata import make_metadata
from sb3_swarm.storage.runs import IMITATION_MODEL
from sb3_swarm.zoo.callbacks import (
    SwarmCheckpointCallback,
    SwarmEvalCallback,
    TrainingProgressCallback,
    TrialSwarmEvalCallback,
    evolution_logging,
)
from sb3_swarm.zoo.monitor import SwarmVecMonitor
from sb3_swarm.zoo.registration import hyperparameter_keys

#: Launcher settings stored in a checkpoint and reused by ``--resume`` (see sb3_swarm.train).
RESUMED_ARGS = ("eval_freq", "eval_episodes", "save_freq", "tensorboard_log", "log_interval",
                "save_replay_buffer", "eval_env_kwargs", "device", "num_threads")
#: env_kwargs that go to ``make_swarm_vec_env`` rather than to the SwarmConfig.
VEC_ENV_KWARGS = ("infos",)


class TrainError(SwarmError, ValueError):
    """A training run cannot start or continue; the message says why, in one line."""


def split_env_kwargs(env_kwargs: dict[str, Any] | None) -> tuple[dict[str, Any], dict[str, Any]]:
    """``(SwarmConfig fields, make_swarm_vec_env keywords)`` of a yaml ``env_kwargs``."""
    env_kwargs = dict(env_kwargs or {})
    if not all(isinstance(key, str) for key in env_kwargs):
        raise TrainError(f"env_kwargs keys must be strings, got {sorted(map(str, env_kwargs))}")
    for key in ("n_robots", "n_tasks", "preset"):
        if key in env_kwargs:
            raise TrainError(f"env_kwargs: {key} comes from --env (e.g. --env N60-M10), not env_kwargs")
    vec_kwargs = {key: env_kwargs.pop(key) for key in VEC_ENV_KWARGS if key in env_kwargs}
    return env_kwargs, vec_kwargs


def restore_replay_buffer(model: BaseAlgorithm, path: str | Path) -> None:
    """Load a pickled replay buffer into ``model`` through its own ``load_replay_buffer`` (the
    project's off-policy base checks that a joint buffer fits), as a :class:`CheckpointError`
    if it does not; an episode left open by the checkpoint ends where it was saved."""
    try:
        model.load_replay_buffer(path)
    except (ValueError, pickle.UnpicklingError, EOFError, AttributeError, TypeError, AssertionError) as error:
        raise CheckpointError(f"cannot restore the replay buffer {path}: {error}") from None


class SwarmExperimentManager(ExperimentManager):
    """``ExperimentManager`` for the swarm env (see the module docstring).

    Takes the zoo's arguments, plus ``resume``: a verified :class:`Checkpoint` to continue
    (its run folder, hyperparameters and seed are reused; ``num_timesteps`` and the replay
    buffer continue).
    """

    def __init__(self, args: Any, algo: str, env_id: str, log_folder: str, *zoo_args: Any,
                 resume: Checkpoint | None = None, **zoo_kwargs: Any) -> None:
        try:
            get_algorithm(algo)
        except UnknownAlgorithmError as error:
            raise TrainError(str(error)) from None
        try:
            parse_preset(env_id)
        except ConfigError as error:
            raise TrainError(f"--env: {error}") from None
        self.resume = resume
        super().__init__(args, algo, env_id, log_folder, *zoo_args, **zoo_kwargs)
        self.action_type = ALGORITHMS[algo].action_type
        self.base_seed = self.seed
        self.interrupted = False
        self.saved_hyperparams: dict[str, Any] = {}
        self.swarm_config: SwarmConfig | None = None
        self.eval_config: SwarmConfig | None = None
        self.eval_callback: SwarmEvalCallback | None = None
        self._monitor_start = 0
        if resume is not None:
            self.save_path = str(resume.run_dir)
            self.params_path = os.path.join(self.save_path, self.env_name)
            self.trained_agent = str(resume.model_path)
            self.continue_training = True
            self._monitor_start = int(resume.manifest["num_timesteps"])
            # continue with fresh scenarios and exploration, not a replay of the first ones
            self.base_seed = int(resume.manifest.get("seed", self.seed))
            self.seed = (self.base_seed + self._monitor_start) % 2**32

    # The env name is a swarm preset, not a gymnasium id: none of the zoo's special cases.
    @staticmethod
    def is_atari(env_id: str) -> bool:
        return False

    @staticmethod
    def is_minigrid(env_id: str) -> bool:
        return False

    @staticmethod
    def is_bullet(env_id: str) -> bool:
        return False

    @staticmethod
    def is_robotics_env(env_id: str) -> bool:
        return False

    @staticmethod
    def is_panda_gym(env_id: str) -> bool:
        return False

    # ------------------------------------------------------------------ hyperparameters
    def read_hyperparameters(self) -> tuple[dict[str, Any], dict[str, Any]]:
        if self.resume is not None:
            hyperparams = dict(self.resume.manifest["hyperparams"])
            stored_env_kwargs = dict(self.resume.manifest.get("env_kwargs") or {})
            if self.env_kwargs and self.env_kwargs != stored_env_kwargs:
                raise CheckpointError(f"the checkpoint was trained with env_kwargs {stored_env_kwargs}; "
                                      f"--env-kwargs cannot change them on --resume")
            hyperparams["env_kwargs"] = stored_env_kwargs
            hyperparams.update(self.custom_hyperparams or {})
        else:
            entry = self._check_conf_file()
            try:
                hyperparams, _ = super().read_hyperparameters()
            except (yaml.YAMLError, KeyError, TypeError, AttributeError) as error:
                raise TrainError(f"cannot read {self.config}: {error}") from None
            except ValueError as error:
                raise TrainError(str(error)) from None
            yaml_env_kwargs = (entry or {}).get("env_kwargs")
            if isinstance(yaml_env_kwargs, dict) and self.env_kwargs:
                # --env-kwargs overrides single keys of the yaml's env_kwargs (the zoo would
                # replace them all, silently dropping e.g. reward_mode)
                hyperparams["env_kwargs"] = {**yaml_env_kwargs, **self.env_kwargs}
                if self._eval_env_kwargs_args is None:
                    self.eval_env_kwargs = hyperparams["env_kwargs"]
        self._check_hyperparameters(hyperparams)
        saved = OrderedDict([(key, hyperparams[key]) for key in sorted(hyperparams)])
        self.saved_hyperparams = dict(saved)
        return hyperparams, saved

    def _check_conf_file(self) -> dict[str, Any] | None:
        """Refuse a missing or malformed yaml with one line; return the entry for the env."""
        path = Path(self.config)
        if path.suffix not in (".yml", ".yaml"):
            return None  # a python file or package, as the zoo allows
        if not path.is_file():
            raise TrainError(f"hyperparameter file not found: {path}")
        try:
            content = yaml.safe_load(path.read_text())
        except yaml.YAMLError as error:
            first = str(error).splitlines()[0] if str(error) else type(error).__name__
            raise TrainError(f"{path} is not valid yaml: {first}") from None
        if not isinstance(content, dict) or not all(isinstance(v, dict) for v in content.values()):
            raise TrainError(f"{path} must map env names (e.g. N60-M10) to hyperparameter mappings")
        if self.env_name.gym_id not in content and "default" not in content:
            raise TrainError(f"no hyperparameters for --env {self.env_name.gym_id} in {path}; it has: "
                             f"{', '.join(map(str, content))}")
        return content.get(self.env_name.gym_id, content.get("default"))

    def _check_hyperparameters(self, hyperparams: dict[str, Any]) -> None:
        cls = ALGORITHMS[self.algo].cls
        unknown = sorted(set(hyperparams) - hyperparameter_keys(cls))
        where = "the checkpoint" if self.resume is not None else self.config
        if unknown:
            raise TrainError(f"unknown hyperparameter(s) {unknown} for {self.algo} ({cls.__name__}) "
                             f"in {where} / -params")
        if "policy" not in hyperparams:
            raise TrainError(f"no 'policy' for {self.algo} on {self.env_name.gym_id} in {where}")
        if self.n_timesteps <= 0 and "n_timesteps" not in hyperparams:
            raise TrainError(f"no 'n_timesteps' for {self.env_name.gym_id} in {where} (or give -n)")
        if hyperparams.get("env_wrapper") is not None:
            raise TrainError("env_wrapper wraps single gymnasium envs; the swarm is vectorized as a "
                             "whole: use vec_env_wrapper")

    def _preprocess_hyperparams(self, hyperparams: dict[str, Any]):
        # DAgger, then evolution strategies, before RL (sb3_swarm.imitation.dagger.imitate,
        # sb3_swarm.imitation.evolution.evolve_model), not constructor arguments
        self.imitation = hyperparams.pop("imitation", None)
        self.evolution = hyperparams.pop("evolution", None)
        try:
            if self.imitation is not None:
                check_imitation_settings(self.imitation)
            if self.evolution is not None:
                check_evolution_settings(self.evolution)
        except ValueError as error:
            raise TrainError(f"{self.config}: {error}") from None
        result = super()._preprocess_hyperparams(hyperparams)
        if not isinstance(self.n_envs, int) or self.n_envs < 1:
            raise TrainError(f"n_envs={self.n_envs!r}: the number of swarm copies must be an integer >= 1")
        eval_kwargs = self._eval_env_kwargs_args
        if eval_kwargs is None:
            eval_kwargs = self.env_kwargs
        self.swarm_config = self._config(self.env_kwargs)
        self.eval_config = self._config(eval_kwargs)
        fit_extractor_to_env(result[0].get("policy_kwargs"), self.swarm_config)
        return result

    def _config(self, env_kwargs: dict[str, Any] | None) -> SwarmConfig:
        fields, _ = split_env_kwargs(env_kwargs)
        if fields.get("action_type", self.action_type) != self.action_type:
            raise TrainError(f"{self.algo} needs action_type={self.action_type!r}; env_kwargs has "
                             f"{fields['action_type']!r}")
        fields["action_type"] = self.action_type
        try:
            return make_config(preset=self.env_name.gym_id, **fields)
        except ConfigError as error:
            raise TrainError(f"env_kwargs: {error}") from None

    # ------------------------------------------------------------------ envs
    def create_envs(self, n_envs: int, eval_env: bool = False, no_log: bool = False) -> VecEnv:
        """The swarm VecEnv of ``n_envs`` copies, with VecMonitor, vec_env_wrapper,
        VecNormalize and frame stacking as the yaml asks."""
        log_dir = None if eval_env or no_log else self.save_path
        env_kwargs = self.eval_env_kwargs if eval_env else self.env_kwargs
        if eval_env and self._eval_env_kwargs_args is None:
            env_kwargs = self.env_kwargs
        fields, vec_kwargs = split_env_kwargs(env_kwargs)
        fields["action_type"] = self.action_type
        try:
            venv: VecEnv = make_swarm_vec_env(preset=self.env_name.gym_id, n_swarms=n_envs,
                                              seed=self.seed, monitor=False, **vec_kwargs, **fields)
        except ConfigError as error:
            raise TrainError(f"env_kwargs: {error}") from None
        filename = None
        if log_dir is not None:
            os.makedirs(log_dir, exist_ok=True)
            filename = os.path.join(log_dir, str(self._monitor_start))
        info_keywords = tuple(self.monitor_kwargs.get("info_keywords", ()))
        env: VecEnv = SwarmVecMonitor(venv, filename=filename, env_id=str(self.env_name.gym_id),
                                      info_keywords=info_keywords)
        if self.vec_env_wrapper is not None:
            env = self.vec_env_wrapper(env)
        env = self._maybe_normalize(env, eval_env)
        if self.frame_stack is not None:
            env = VecFrameStack(env, self.frame_stack)
        return env

    def _maybe_normalize(self, env: VecEnv, eval_env: bool) -> VecEnv:
        path = self.resume.file(VECNORMALIZE) if self.resume is not None else None
        if path is None:
            return super()._maybe_normalize(env, eval_env)
        env = VecNormalize.load(str(path), env)
        if eval_env:
            env.training, env.norm_reward = False, False
        return env

    # ------------------------------------------------------------------ callbacks
    def create_callbacks(self) -> None:
        progress = TrainingProgressCallback() if self.show_progress else None
        if progress is not None:
            self.callbacks.append(progress)
        if self.save_freq > 0:
            self.callbacks.append(SwarmCheckpointCallback(self.save_freq, self.save_checkpoint,
                                                          verbose=self.verbose))
        if self.eval_freq > 0 and not self.optimize_hyperparameters:
            from rl_zoo3.callbacks import SaveVecNormalizeCallback

            self.eval_callback = SwarmEvalCallback(
                self.eval_config, eval_freq=self.eval_freq, n_scenarios=self.n_eval_episodes,
                best_model_save_path=self.save_path, log_path=self.save_path,
                callback_on_new_best=SaveVecNormalizeCallback(save_freq=1, save_path=self.params_path),
                resume=self.resume is not None, verbose=self.verbose)
            self.callbacks.append(self.eval_callback)
            if progress is not None:
                progress.eval_callback = self.eval_callback

    # ------------------------------------------------------------------ models
    def attach_metadata(self, model: BaseAlgorithm) -> BaseAlgorithm:
        """Give ``model`` its ``swarm_metadata`` (project algorithms set their own)."""
        if getattr(model, "swarm_metadata", None) is None:
            model.swarm_metadata = make_metadata(self.algo, self.swarm_config)
        return model

    def setup_experiment(self):
        results = super().setup_experiment()
        if results is not None:
            self.attach_metadata(results[0])
        return results

    def _save_config(self, saved_hyperparams: dict[str, Any]) -> None:
        if self.resume is None:  # a resumed run keeps its original config.yml / args.yml
            super()._save_config(saved_hyperparams)
        else:
            print(f"Log path: {self.save_path}")

    def _load_pretrained_agent(self, hyperparams: dict[str, Any], env: VecEnv) -> BaseAlgorithm:
        print("Loading pretrained agent")
        hyperparams = {k: v for k, v in hyperparams.items() if k not in ("policy", "policy_kwargs")}
        try:
            model = ALGOS[self.algo].load(self.trained_agent, env=env, seed=self.seed,
                                          tensorboard_log=self.tensorboard_log, verbose=self.verbose,
                                          device=self.device, **hyperparams)
        except (ValueError, KeyError, zipfile.BadZipFile, RuntimeError, pickle.UnpicklingError,
                AssertionError) as error:
            lines = [line.strip() for line in str(error).splitlines() if line.strip()]
            message = "; ".join(lines[:2]) or type(error).__name__
            raise CheckpointError(f"cannot load {self.trained_agent} for {self.algo} on "
                                  f"{self.env_name.gym_id}: {message}") from None
        buffer_path = os.path.join(os.path.dirname(self.trained_agent), REPLAY_BUFFER)
        if os.path.exists(buffer_path) and hasattr(model, "replay_buffer"):
            print("Loading replay buffer")
            restore_replay_buffer(model, buffer_path)
        return model

    def save_checkpoint(self, model: BaseAlgorithm) -> Path:
        """Write an atomic checkpoint of ``model`` (and its replay buffer) in the run folder."""
        self.attach_metadata(model)
        manifest = {
            "algo": self.algo, "env": str(self.env_name.gym_id), "seed": self.base_seed,
            "n_timesteps": int(self.n_timesteps), "hyperparams": self.saved_hyperparams,
            "env_kwargs": dict(self.env_kwargs or {}), "swarm_metadata": model.swarm_metadata,
            "run_args": {name: getattr(self.args, name) for name in RESUMED_ARGS
                         if hasattr(self.args, name)},
        }
        return write_checkpoint(self.save_path, model, manifest)

    def learn(self, model: BaseAlgorithm) -> None:
        """Train to ``n_timesteps`` in total; on Ctrl-C / SIGTERM write a checkpoint, say
        where and how to resume, and set :attr:`interrupted`."""
        kwargs: dict[str, Any] = {}
        if self.log_interval > -1:
            kwargs["log_interval"] = self.log_interval
        elif self.log_interval < -1:
            kwargs["log_interval"] = None
        if self.callbacks:
            kwargs["callback"] = self.callbacks
        total = int(self.n_timesteps)
        if self.resume is not None:
            kwargs["reset_num_timesteps"] = False
            total = max(total - int(model.num_timesteps), 0)
            print(f"Resuming at {model.num_timesteps} timesteps; {total} to go")

        def terminate(signum, frame):
            raise KeyboardInterrupt

        previous = signal.getsignal(signal.SIGTERM)
        previous_int = signal.getsignal(signal.SIGINT)
        try:
            signal.signal(signal.SIGTERM, terminate)
            # a parent may have left SIGINT ignored (Python then keeps it so): Ctrl-C must
            # always reach the checkpoint below
            signal.signal(signal.SIGINT, signal.default_int_handler)
        except ValueError:  # not the main thread
            previous = previous_int = None
        imitating = self.imitation is not None and self.resume is None
        try:
            if imitating:
                history = imitate(model, seed=self.seed or 0, verbose=self.verbose, **self.imitation)
                print(f"Imitation of {self.imitation.get('teacher', 'oracle')}: "
                      f"{history[-1]['samples']} samples, loss {history[-1]['loss']:.3f}")
                if self.evolution is not None:  # the start of evolution, kept to compare with
                    atomic_save_model(self.attach_metadata(model),
                                      os.path.join(self.save_path, IMITATION_MODEL))
            imitating = False
            progress = getattr(model, "evolution_progress", None)  # a checkpoint's, mid-evolution
            if self.evolution is not None and (self.resume is None or progress is not None):
                if progress is not None:
                    print(f"Resuming evolution after {len(progress.history) - 1} iterations")
                history = evolve_model(model, seed=self.seed or 0, progress=progress,
                                       on_iteration=evolution_logging(model, self.resume is not None),
                                       **self.evolution)
                print(f"Evolution strategies: {len(history) - 1} iterations, moved "
                      f"{history[-1]['step']:.3f} from the start")
            model.learn(total, **kwargs)
        except KeyboardInterrupt:
            self.interrupted = True
            for callback in self.callbacks:  # close a progress bar before printing
                if isinstance(callback, TrainingProgressCallback):
                    callback.on_training_end()
            if imitating:  # DAgger changed the actor already: no state to go on from
                print("Interrupted during imitation: nothing to resume, run the command again",
                      file=sys.stderr)
                return
            path = self.save_checkpoint(model)
            progress = getattr(model, "evolution_progress", None)
            where = (f"in evolution after {len(progress.history) - 1} iterations"
                     if progress is not None else f"at {model.num_timesteps} timesteps")
            print(f"Interrupted {where}: checkpoint (model and replay buffer) saved in {path}\n"
                  f"Continue with: sb3-swarm train --resume {self.save_path}", file=sys.stderr)
        finally:
            if previous is not None:
                signal.signal(signal.SIGTERM, previous)
                signal.signal(signal.SIGINT, previous_int)
            try:
                model.env.close()
            except EOFError:
                pass

    def save_trained_model(self, model: BaseAlgorithm) -> None:
        """The final ``<run>/<env>.zip`` (with swarm metadata), written atomically, plus the
        replay buffer (``--save-replay-buffer``) and VecNormalize statistics."""
        self.attach_metadata(model)
        print(f"Saving to {self.save_path}")
        atomic_save_model(model, f"{self.save_path}/{self.env_name}.zip")
        if hasattr(model, "save_replay_buffer") and self.save_replay_buffer:
            print("Saving replay buffer")
            atomic_save(model.save_replay_buffer, os.path.join(self.save_path, REPLAY_BUFFER))
        if self.normalize:
            vec_normalize = model.get_vec_normalize_env()
            os.makedirs(self.params_path, exist_ok=True)
            atomic_save(vec_normalize.save, os.path.join(self.params_path, "vecnormalize.pkl"))

    # ------------------------------------------------------------------ Optuna
    def objective(self, trial: optuna.Trial) -> float:
        """One Optuna trial: the zoo's sampled hyperparameters, scored by validation NATU."""
        kwargs = self._hyperparams.copy()
        sampled = HYPERPARAMS_SAMPLER[self.algo](
            trial, self.n_actions, self.n_envs, {"using_her_replay_buffer": False, "her_kwargs": {}})
        kwargs.update(sampled)
        env = self.create_envs(self.n_envs, no_log=True)
        model = ALGOS[self.algo](env=env, tensorboard_log=None, seed=None,
                                 verbose=self.verbose if self.verbose >= 2 else 0,
                                 device=self.device, **kwargs)
        self.attach_metadata(model)
        eval_freq = max(int(self.n_timesteps) // max(int(self.n_evaluations or 1), 1), 1)
        path = None
        if self.optimization_log_path is not None:
            path = os.path.join(self.optimization_log_path, f"trial_{trial.number!s}")
        callback = TrialSwarmEvalCallback(trial, self.eval_config, eval_freq=eval_freq,
                                          n_scenarios=self.n_eval_episodes,
                                          best_model_save_path=path, log_path=path, verbose=0)
        callbacks = [*get_callback_list({"callback": self.specified_callbacks}), callback]
        try:
            model.learn(self.n_timesteps, callback=callbacks)  # validated at the end, too
        except (AssertionError, ValueError) as error:
            print(f"trial {trial.number} pruned: {error}")
            raise optuna.exceptions.TrialPruned() from error
        finally:
            env.close()
        if callback.is_pruned:
            raise optuna.exceptions.TrialPruned()
        return callback.last_natu
