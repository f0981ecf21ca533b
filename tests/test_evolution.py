"""Evolution strategies on the swarm's return (sb3_swarm.imitation.evolution): its lockstep
episodes score as single ones (a comm actor's too), it lifts a degraded student, moves only its
subspace, keeps the best validated parameters, gives the same actor with one process or two,
resumes after Ctrl-C to the same end, and refuses bad settings by name."""

import copy
import dataclasses

import numpy as np
import pytest
import torch as th

from sb3_swarm import LIA_MADDPG
from sb3_swarm.envs.world import SwarmWorld
from sb3_swarm.imitation.dagger import validate
from sb3_swarm.imitation.evolution import (
    SUBSPACES,
    EvolutionConfig,
    EvolutionInterrupted,
    check_evolution_settings,
    evolve,
    evolve_model,
    subspace_parameters,
    swarm_utilities,
)
from sb3_swarm.imitation.rollout import student_choices
from sb3_swarm.storage.metadata import preset_configs
from sb3_swarm.storage.runs import IMITATION_MODEL

STUDENT = "policies/seeds/lia_maddpg-imitation-N60-M10.zip"
COMM = "policies/lia_maddpg-comm-N60-M10.zip"  # bid lists: needs whole swarms


def small_world(model):
    (config,) = preset_configs(model.swarm_metadata, ["N12-M3"])
    return dataclasses.replace(config, max_cycles=40)


def muted_student():
    """The shipped student with its output layer's weights zeroed: every task scores the same,
    so every robot heads for the first one."""
    model = LIA_MADDPG.load(STUDENT)
    with th.no_grad():
        model.policy.actor.net.out.weight.zero_()
    return model, small_world(model)


def without_seconds(history):
    return [{**row, "seconds": 0} for row in history]


def utilities_one_at_a_time(actor, config, seeds):
    """The swarm's utility in each episode, driven alone (one world at a time)."""
    alone = []
    for seed in seeds:
        world = SwarmWorld(config)
        world.reset(seed)
        while not world.done:
            world.step(student_choices(actor, world, world.observe()))
        alone.append(world.utility().sum())
    return alone


def test_episodes_in_lockstep_score_as_one_at_a_time():
    """The lockstep episodes of swarm_utilities each score what the student earns alone."""
    model = LIA_MADDPG.load(STUDENT)
    actor, config, seeds = model.policy.actor, small_world(model), [3, 4, 5, 6]
    alone = utilities_one_at_a_time(actor, config, seeds)
    lockstep = swarm_utilities(actor, config, seeds)
    assert len(set(alone)) == len(seeds)  # the episodes differ, so a mix-up would show
    np.testing.assert_array_equal(lockstep, alone)


def test_a_comm_actor_scores_in_lockstep_as_alone_and_evolves_its_subspace():
    """A comm actor's lockstep episodes (an (episodes, robots, obs) batch, its messages within
    each swarm) each score what it earns alone, and evolve moves only its subspace."""
    model = LIA_MADDPG.load(COMM)
    actor, config, seeds = model.policy.actor, small_world(model), [3, 4, 5]
    alone = utilities_one_at_a_time(actor, config, seeds)
    assert len(set(alone)) == len(seeds)
    np.testing.assert_array_equal(swarm_utilities(actor, config, seeds), alone)
    before = {name: p.detach().clone() for name, p in actor.named_parameters()}
    evolve(actor, [config], EvolutionConfig(iterations=1, pairs=2, scenarios=2))
    moved = {name for name, p in actor.named_parameters() if not th.equal(p, before[name])}
    assert moved and all(name.startswith(SUBSPACES["affine"]) for name in moved)


def test_the_full_subspace_moves_every_weight_matrix_by_its_fan_in():
    """One iteration in the full subspace moves every parameter; Adam's first step moves each
    scaled coordinate by the learning rate, so a bias or layer norm by 0.01 and an entry of a
    weight matrix outside the affine set by 0.01 / sqrt(fan_in)."""
    model = LIA_MADDPG.load(STUDENT)
    actor = model.policy.actor
    before = {name: p.detach().clone() for name, p in actor.named_parameters()}
    evolve(actor, [small_world(model)], EvolutionConfig(iterations=1, pairs=2, scenarios=2,
                                                        learning_rate=0.01, subspace="full"))
    for name, p in actor.named_parameters():
        fan_in = 1 if p.dim() == 1 or name.startswith(SUBSPACES["affine"]) else p.shape[1]
        moved = (p.detach() - before[name]).abs()
        np.testing.assert_allclose(moved.numpy(), 0.01 / np.sqrt(fan_in), rtol=1e-3, err_msg=name)


def test_evolution_lifts_a_student_whose_output_layer_was_muted():
    """Two iterations of 4 antithetic pairs on the output layer find the direction back: seeds
    0-5 lift validation NATU from -0.944 to -0.04 .. 0.20 (local_auction: 0.09); the test asks
    +0.5."""
    model, config = muted_student()
    settings = EvolutionConfig(iterations=2, pairs=4, scenarios=2, sigma=0.1, learning_rate=0.1,
                               subspace="output", validate_every=2)
    history = evolve(model.policy.actor, [config], settings, seed=0, validation=[config],
                     validation_scenarios=4)
    key = "natu N12-M3"
    assert history[-1][key] > history[0][key] + 0.5


def test_evolution_moves_only_its_subspace_and_is_the_same_with_two_workers():
    _, config = muted_student()
    reference, *actors = (LIA_MADDPG.load(STUDENT).policy.actor for _ in range(3))
    settings = EvolutionConfig(iterations=1, pairs=2, scenarios=1, subspace="output")
    histories = [evolve(actor, [config], settings, seed=1, workers=workers)
                 for actor, workers in zip(actors, (1, 2))]
    assert histories[0][1]["step"] > 0
    assert without_seconds(histories[0]) == without_seconds(histories[1])
    moved = {name for name, p in actors[0].named_parameters()
             if not th.equal(p, reference.get_parameter(name))}
    assert moved == {"net.out.weight", "net.out.bias"}
    assert all(th.equal(p, q) for p, q in zip(actors[0].parameters(), actors[1].parameters()))


def test_evolution_ends_at_the_best_validated_parameters():
    """Steps far too long (learning rate 1) take the shipped student below where it started;
    the actor left behind is the best validated one, not the last."""
    model = LIA_MADDPG.load(STUDENT)
    config = small_world(model)
    settings = EvolutionConfig(iterations=2, pairs=2, scenarios=1, sigma=0.1, learning_rate=1.0,
                               subspace="output", validate_every=1)
    history = evolve(model.policy.actor, [config], settings, seed=2, validation=[config],
                     validation_scenarios=2)
    key = "natu N12-M3"
    best = max(row[key] for row in history)
    assert history[-1][key] < best
    assert validate(model.policy.actor, [config], 2)[key] == best


def test_evolve_model_synchronises_the_target_actor_and_keeps_the_history():
    model, _ = muted_student()
    history = evolve_model(model, scales=["N12-M3"], iterations=1, pairs=1, scenarios=1,
                           subspace="output")
    assert model.evolution_history is history and len(history) == 2
    for p, q in zip(model.policy.actor.parameters(), model.policy.actor_target.parameters()):
        assert th.equal(p, q)
    assert not th.equal(model.policy.actor.net.out.weight, th.zeros_like(model.policy.actor.net.out.weight))


def test_the_shipped_lia_mappo_and_lia_maddpg_students_evolve_alike():
    """Evolution reads only the actor, and the two imitation policies carry the same one: the
    shipped policies/lia_mappo-N60-M10.zip is the LIA_MADDPG run's evolved actor copied in."""
    from sb3_swarm.mappo import LIA_MAPPO

    models = [LIA_MADDPG.load(STUDENT), LIA_MAPPO.load("policies/seeds/lia_mappo-imitation-N60-M10.zip")]
    settings = dict(scales=["N12-M3"], iterations=1, pairs=2, scenarios=1, subspace="output")
    first, second = (without_seconds(evolve_model(model, **settings)) for model in models)
    assert first == second and first[1]["step"] > 0
    assert all(th.equal(p, q) for p, q in zip(*(m.policy.actor.parameters() for m in models)))
    shipped = LIA_MAPPO.load("policies/lia_mappo-N60-M10.zip").policy.actor.state_dict()
    evolved = LIA_MADDPG.load("policies/lia_maddpg-N60-M10.zip").policy.actor.state_dict()
    assert all(th.equal(shipped[name], evolved[name]) for name in evolved)


def test_an_interrupted_evolution_goes_on_to_the_same_end():
    """Ctrl-C after iteration 2 of 4: the actor holds the best validated parameters so far, and
    going on from the progress ends where the run that was not interrupted ends, bit for bit."""
    _, config = muted_student()
    settings = EvolutionConfig(iterations=4, pairs=2, scenarios=1, sigma=0.1, learning_rate=0.1,
                               subspace="output", validate_every=1)
    whole, stopped = (LIA_MADDPG.load(STUDENT).policy.actor for _ in range(2))
    history = evolve(whole, [config], settings, seed=2, validation=[config], validation_scenarios=2)

    def ctrl_c(row):
        if row.get("iteration") == 2:
            raise KeyboardInterrupt

    with pytest.raises(EvolutionInterrupted) as stop:
        evolve(stopped, [config], settings, seed=2, validation=[config], validation_scenarios=2,
               on_iteration=ctrl_c)
    progress = stop.value.progress
    assert without_seconds(progress.history) == without_seconds(history[:3])
    held = th.nn.utils.parameters_to_vector(subspace_parameters(stopped, "output"))
    assert th.equal(held, th.as_tensor(progress.best_theta, dtype=th.float32))
    resumed = evolve(stopped, [config], settings, seed=2, validation=[config],
                     validation_scenarios=2, progress=progress)
    assert without_seconds(resumed) == without_seconds(history)
    assert all(th.equal(p, q) for p, q in zip(whole.parameters(), stopped.parameters()))


def test_zoo_yaml_evolution_interrupted_resumes_where_it_stopped(tmp_path, capsys, monkeypatch):
    """Ctrl-C inside the second iteration of a yaml run's evolution leaves a checkpoint; --resume
    goes on from iteration 1 and ends with the actor an uninterrupted evolution of the same
    imitation policy ends with."""
    from test_imitation import IMITATION_YAML

    from sb3_swarm.imitation import evolution
    from sb3_swarm.mappo import LIA_MAPPO
    from sb3_swarm.train import train

    settings = {"iterations": 3, "pairs": 2, "scenarios": 1, "subspace": "output",
                "validation_scales": ["N12-M3"], "validation_scenarios": 2, "validate_every": 1}
    conf = tmp_path / "lia_mappo.yml"
    conf.write_text(IMITATION_YAML.replace(
        "{IMITATION}", "{teacher: oracle, rounds: 1, episodes: 2, epochs: 1}\n  evolution: "
        + str(settings).replace("'", "")))
    calls, rank_gradient = [], evolution.rank_gradient

    def ctrl_c_in_the_second_iteration(*args):  # rank_gradient runs once an iteration
        calls.append(1)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return rank_gradient(*args)

    monkeypatch.setattr(evolution, "rank_gradient", ctrl_c_in_the_second_iteration)
    argv = ["--algo", "lia_mappo", "--env", "N12-M3", "--conf", str(conf), "--seed", "1",
            "-f", str(tmp_path / "logs"), "--eval-freq", "100000", "--verbose", "0"]
    stopped = train(argv)
    assert stopped.interrupted
    assert "Interrupted in evolution after 1 iterations" in capsys.readouterr().err
    resumed = train(["--resume", str(stopped.save_path), "--verbose", "0"])
    assert not resumed.interrupted and len(calls) == 2 + 2  # iterations 2 and 3, not again 1
    assert "Resuming evolution after 1 iterations" in capsys.readouterr().out
    reference = LIA_MAPPO.load(stopped.save_path / IMITATION_MODEL)
    history = evolve_model(reference, seed=1, **settings)
    model = LIA_MAPPO.load(resumed.model_path)
    assert without_seconds(model.evolution_history) == without_seconds(history)
    assert model.evolution_progress is None
    assert all(th.equal(p, q) for p, q in zip(model.policy.actor.parameters(),
                                               reference.policy.actor.parameters()))


def test_each_config_gets_its_own_number_of_scenarios_and_counts_alike(monkeypatch):
    """``scenarios=[2, 1]``: every iteration scores 2 new seeds at the first config and 1 at the
    second, and the fitness is the mean of the two configs' mean NATU (not of the 3 scenarios)."""
    from sb3_swarm.evaluation.evaluate import scenario_bounds
    from sb3_swarm.imitation import evolution

    model, small = muted_student()
    configs = [small, dataclasses.replace(small, n_robots=8)]
    calls = []

    def recorded(score, theta, directions, sigma, configs, seeds):
        fitness = perturbed_fitness(score, theta, directions, sigma, configs, seeds)
        calls.append((seeds, fitness[0]))
        return fitness

    perturbed_fitness = evolution.perturbed_fitness
    monkeypatch.setattr(evolution, "perturbed_fitness", recorded)
    actor = model.policy.actor
    start = copy.deepcopy(actor)
    evolve(actor, configs, EvolutionConfig(iterations=2, pairs=1, scenarios=[2, 1]))
    assert [[len(s) for s in seeds] for seeds, _ in calls] == [[2, 1], [2, 1]]
    first, second = calls[0][0], calls[1][0]
    assert not set(first[0]) & set(second[0]) and first[1] != second[1]
    natu = [np.mean(swarm_utilities(start, config, seeds) / scenario_bounds(config, seeds))
            for config, seeds in zip(configs, first)]
    assert calls[0][1] == pytest.approx(np.mean(natu))
    with pytest.raises(ValueError, match="scenarios"):
        evolve(actor, configs, EvolutionConfig(iterations=1, pairs=1, scenarios=[2]))


@pytest.mark.parametrize("field, value", [("iterations", 0), ("pairs", 1.5), ("sigma", 0.0),
                                          ("learning_rate", -1.0), ("subspace", "all"),
                                          ("scenarios", True), ("scenarios", [8, 0]),
                                          ("scenarios", [])])
def test_bad_evolution_settings_name_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        EvolutionConfig(**{field: value})
    with pytest.raises(ValueError, match=field):
        check_evolution_settings({field: value})


@pytest.mark.parametrize("settings, match", [
    ({"scales": "N60-M10"}, "evolution.scales"), ({"workers": 0}, "evolution.workers"),
    ({"validation_scales": []}, "evolution.validation_scales"), ({"rounds": 3}, "rounds"),
    ({"iterations": 200, "scenarios": 8}, "at most 1000"),
    ({"scales": ["N30-M5", "N60-M10"], "scenarios": [16, 8, 8]}, "one count per config")])
def test_bad_evolution_recipes_name_the_key(settings, match):
    with pytest.raises(ValueError, match=match):
        check_evolution_settings(settings)


def test_evolution_refuses_an_actor_without_the_subspace_and_a_seed_out_of_range():
    model, config = muted_student()
    with pytest.raises(ValueError, match="no parameter named"):
        subspace_parameters(th.nn.Linear(2, 2), "output")
    with pytest.raises(ValueError, match="seed"):
        evolve(model.policy.actor, [config], EvolutionConfig(iterations=1), seed=30)


def test_zoo_yaml_evolution_runs_after_imitation_and_before_rl(tmp_path, capsys):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator
    from test_imitation import IMITATION_YAML

    from sb3_swarm.cli import main
    from sb3_swarm.mappo import LIA_MAPPO

    conf = tmp_path / "lia_mappo.yml"
    conf.write_text(IMITATION_YAML.replace(
        "{IMITATION}", "{teacher: oracle, rounds: 1, episodes: 2, epochs: 1}\n  evolution: "
        "{iterations: 1, pairs: 2, scenarios: 1, subspace: output, validation_scales: [N12-M3], "
        "validation_scenarios: 2}"))
    argv = ["train", "--algo", "lia_mappo", "--env", "N12-M3", "--conf", str(conf), "--seed", "0",
            "-f", str(tmp_path / "logs"), "--eval-freq", "100000", "-tb", str(tmp_path / "tb")]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert out.index("Imitation of oracle") < out.index("Evolution strategies: 1 iterations")
    # the iterations are logged in the run's one tensorboard folder, beside the validations
    (run,) = (tmp_path / "tb" / "N12-M3").iterdir()
    events = EventAccumulator(str(run))
    events.Reload()
    tags = set(events.Tags()["scalars"])
    assert {"evolution/base", "evolution/step", "evolution/natu_N12-M3", "eval/natu"} <= tags
    assert [event.step for event in events.Scalars("evolution/natu_N12-M3")] == [0, 1]
    model = LIA_MAPPO.load(next((tmp_path / "logs").rglob("N12-M3.zip")))
    assert model.evolution_history[1]["step"] > 0 and "natu N12-M3" in model.evolution_history[0]
    # the imitation policy evolution started from is kept beside it, differing in the subspace
    start = LIA_MAPPO.load(next((tmp_path / "logs").rglob(IMITATION_MODEL))).policy.actor.state_dict()
    moved = [name for name, p in model.policy.actor.named_parameters() if not th.equal(p, start[name])]
    assert moved == [name for name, _ in model.policy.actor.named_parameters()
                     if name.startswith(SUBSPACES["output"])]


def test_zoo_yaml_bad_evolution_is_one_line(tmp_path, capsys):
    from test_imitation import refused_training

    err = refused_training(tmp_path, capsys, "{rounds: 1}\n  evolution: {sigmaa: 0.1}")
    assert "'sigmaa'" in err and "\n" not in err


def test_the_evolution_recipe_passes_its_checks():
    import yaml

    from sb3_swarm.imitation.dagger import check_imitation_settings

    entry = yaml.safe_load(open("zoo_configs/lia_maddpg_es.yml"))["N60-M10"]
    check_imitation_settings(entry["imitation"])
    check_evolution_settings(entry["evolution"])
    assert entry["learning_starts"] == entry["n_timesteps"]  # no RL gradient step after it
