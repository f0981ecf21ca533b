"""SB3's ``net_arch`` in ``policy_kwargs`` for every project algorithm (sb3_swarm.common.net_arch).

``net_arch=[w] * d`` builds the network ``hidden=w, n_hidden=d`` builds (the same parameters
from the same seed), saves and loads; the dict form sizes actor and critic apart where a
policy has both; what a residual MLP cannot be is refused naming ``net_arch``; the zoo yamls'
``net_arch`` builds what their former ``hidden`` / ``n_hidden`` built.
"""

from pathlib import Path

import numpy as np
import pytest
import torch as th
import yaml

from sb3_swarm.algorithms import ALGORITHMS
from sb3_swarm.common.net_arch import NetworkSizes, residual_size, resolve_net_arch
from sb3_swarm.common.torch_layers import ResidualMLP
from sb3_swarm.envs import make_swarm_vec_env

PROJECT = sorted(name for name, entry in ALGORITHMS.items() if entry.cls.__module__.startswith("sb3_swarm"))
#: The critic's key of SB3's dict form; absent: one network (list form only).
CRITIC_KEY = {"lia_maddpg": "qf", "maddpg": "qf", "maac": "qf", "lia_maac": "qf",
              "mappo": "vf", "lia_mappo": "vf"}
#: What an algorithm needs besides policy_kwargs to build (MADDPG: the joint critic).
ALGORITHM_KWARGS = {"maddpg": {"critic_input": "joint"}}
#: Algorithm arguments of a zoo yaml entry that shape the policy's networks.
SHAPING = ("critic_input", "critic_task_features", "critic_competition", "attention",
           "attention_heads", "lia_alpha", "centralized_value")
CONFIGS = Path(__file__).resolve().parents[1] / "zoo_configs"


def make_env(name: str):
    return make_swarm_vec_env(n_robots=3, n_tasks=2, max_tasks=3, alpha=2, seed=0, max_cycles=10,
                              action_type=ALGORITHMS[name].action_type)


def build(name: str, policy_kwargs: dict, env=None, **kwargs):
    entry = ALGORITHMS[name]
    return entry.cls("MlpPolicy", env if env is not None else make_env(name), seed=0,
                     policy_kwargs=dict(policy_kwargs), **{**ALGORITHM_KWARGS.get(name, {}), **kwargs})


def shapes(model) -> dict[str, tuple[int, ...]]:
    return {key: tuple(value.shape) for key, value in model.policy.state_dict().items()}


def residual_sizes(module: th.nn.Module) -> list[tuple[int, int]]:
    """(width, depth) of every ResidualMLP in ``module``."""
    return [(net.inp.out_features, len(net.norms)) for net in module.modules()
            if isinstance(net, ResidualMLP)]


def critic_of(model) -> th.nn.Module:
    policy = model.policy
    return policy.value_net if hasattr(policy, "value_net") else policy.critic


# ---------------------------------------------------------------------------- the translation
def test_the_list_form_is_width_and_depth():
    assert residual_size([64, 64, 64]) == (64, 3)
    assert resolve_net_arch([32, 32], critic_key="qf", policy="P") == NetworkSizes(32, 2)
    assert resolve_net_arch(None, critic_key="qf", policy="P") == NetworkSizes(128, 2)
    assert resolve_net_arch(None, critic_key=None, policy="P", hidden=16) == NetworkSizes(16, 2)
    # the list sets what hidden / n_hidden set: a per-task actor's own width stays apart
    assert resolve_net_arch([32], critic_key="qf", policy="P", actor_hidden=8) == NetworkSizes(32, 1, 8)


def test_the_dict_form_sizes_actor_and_critic_apart():
    sizes = resolve_net_arch({"pi": [16] * 3, "vf": [64, 64]}, critic_key="vf", policy="P")
    assert sizes == NetworkSizes(64, 2, 16, 3) and sizes.actor_depth == 3
    assert resolve_net_arch({"pi": [16]}, critic_key="qf", policy="P") == NetworkSizes(128, 2, 16, 1)
    assert resolve_net_arch({"qf": [16]}, critic_key="qf", policy="P", actor_hidden=8) == \
        NetworkSizes(16, 1, 8, None)


@pytest.mark.parametrize("net_arch,match", [
    ([64, 32], r"net_arch=\[64, 32\].*widths must be equal"),
    ([], r"net_arch=\[\].*at least one hidden layer"),
    ([64, 0], "net_arch.*positive integers"),
    ("64", "net_arch.*list of layer widths"),
    ({"pi": [32], "vf": [32]}, r"net_arch: unknown key\(s\) \['vf'\].*'pi'.*'qf'"),
    ({"pi": [32, 16]}, r"net_arch\['pi'\]=\[32, 16\].*widths must be equal"),
])
def test_what_a_residual_mlp_cannot_be_is_refused_naming_net_arch(net_arch, match):
    with pytest.raises(ValueError, match=match):
        resolve_net_arch(net_arch, critic_key="qf", policy="P")


def test_net_arch_and_the_keywords_it_replaces_are_refused_together():
    with pytest.raises(ValueError, match="net_arch.*hidden.*give one"):
        resolve_net_arch([32, 32], critic_key="qf", policy="P", hidden=32)
    with pytest.raises(ValueError, match="net_arch.*actor_hidden.*give one"):
        resolve_net_arch({"pi": [32]}, critic_key="qf", policy="P", actor_hidden=32)
    with pytest.raises(ValueError, match="P has one network.*not a dict"):
        resolve_net_arch({"qf": [32]}, critic_key=None, policy="P")


# ---------------------------------------------------------------------------- every algorithm
@pytest.mark.parametrize("name", PROJECT)
def test_the_list_builds_what_hidden_and_n_hidden_build_and_saves(name, tmp_path):
    old = build(name, {"hidden": 32, "n_hidden": 2})
    new = build(name, {"net_arch": [32, 32]})
    assert shapes(new) == shapes(old)
    for a, b in zip(old.policy.state_dict().values(), new.policy.state_dict().values()):
        th.testing.assert_close(a, b)  # the same modules in the same order: the same init
    assert (new.policy.hidden, new.policy.n_hidden) == (32, 2)
    env = make_env(name)
    obs = env.reset()
    actions, _ = new.predict(obs, deterministic=True)
    new.save(tmp_path / "model.zip")
    loaded = ALGORITHMS[name].cls.load(tmp_path / "model.zip", env=env)
    assert loaded.policy_kwargs["net_arch"] == [32, 32]
    assert shapes(loaded) == shapes(new)
    np.testing.assert_array_equal(actions, loaded.predict(obs, deterministic=True)[0])
    # the policy's own constructor parameters are its resolved sizes, as a former zip's
    parameters = new.policy._get_constructor_parameters()
    assert (parameters["hidden"], parameters["n_hidden"]) == (32, 2) and "net_arch" not in parameters


@pytest.mark.parametrize("name", PROJECT)
def test_a_deeper_list_builds_deeper_networks(name):
    model = build(name, {"net_arch": [32] * 3})
    assert (32, 3) in residual_sizes(critic_of(model) if name in CRITIC_KEY else model.policy)


@pytest.mark.parametrize("name", sorted(CRITIC_KEY))
def test_the_dict_sets_actor_and_critic_apart(name, tmp_path):
    net_arch = {"pi": [16] * 3, CRITIC_KEY[name]: [32, 32]}
    model = build(name, {"net_arch": net_arch})
    assert residual_sizes(model.policy.actor) == [(16, 3)]
    assert residual_sizes(critic_of(model)) == [(32, 2)]
    same = build(name, {"hidden": 32, "n_hidden": 2, "actor_hidden": 16, "actor_n_hidden": 3})
    assert shapes(same) == shapes(model)
    env = make_env(name)
    obs = env.reset()
    model.save(tmp_path / "model.zip")
    loaded = ALGORITHMS[name].cls.load(tmp_path / "model.zip", env=env)
    assert residual_sizes(loaded.policy.actor) == [(16, 3)]
    np.testing.assert_array_equal(model.predict(obs, deterministic=True)[0],
                                  loaded.predict(obs, deterministic=True)[0])


@pytest.mark.parametrize("name", PROJECT)
def test_an_unequal_list_is_refused_naming_net_arch(name):
    with pytest.raises(ValueError, match=r"net_arch=\[64, 32\].*equal"):
        build(name, {"net_arch": [64, 32]})


@pytest.mark.parametrize("name", PROJECT)
def test_an_unknown_key_is_refused_naming_net_arch(name):
    critic_key = CRITIC_KEY.get(name)
    wrong = {"qf": "vf", "vf": "qf"}.get(critic_key, "qf")
    match = r"net_arch: unknown key\(s\)" if critic_key else "net_arch.*one network.*not a dict"
    with pytest.raises(ValueError, match=match):
        build(name, {"net_arch": {"pi": [32], wrong: [32]}})


# ---------------------------------------------------------------------------- the zoo yamls
def yaml_entries():
    """(file, env entry, algorithm) of every zoo yaml entry of a project algorithm with net_arch."""
    names = sorted(PROJECT, key=len, reverse=True)
    for path in sorted(CONFIGS.glob("*.yml")):
        name = next((n for n in names if path.stem.startswith(n)), None)
        if name is None:
            continue
        for env_id, entry in yaml.safe_load(path.read_text()).items():
            if "net_arch" in str(entry.get("policy_kwargs", "")):
                yield pytest.param(path.name, entry, name, id=f"{path.stem}-{env_id}")


@pytest.mark.parametrize("file,entry,name", list(yaml_entries()))
def test_a_yamls_net_arch_builds_what_its_hidden_and_n_hidden_built(file, entry, name):
    policy_kwargs = eval(entry["policy_kwargs"])  # as rl-zoo evaluates it
    net_arch = policy_kwargs.pop("net_arch")
    assert net_arch == [128, 128], file  # the former hidden=128, n_hidden=2
    kwargs = {key: entry[key] for key in SHAPING if key in entry}
    env = make_env(name)
    converted = build(name, {**policy_kwargs, "net_arch": net_arch}, env=env, **kwargs)
    former = build(name, {**policy_kwargs, "hidden": 128, "n_hidden": 2}, env=env, **kwargs)
    assert shapes(converted) == shapes(former)


def test_every_project_algorithm_has_a_converted_yaml():
    assert {param.values[2] for param in yaml_entries()} == set(PROJECT)
