"""The one ``key:value`` reader of the command line (``--env-kwargs``, ``-params``)."""

import pytest

from sb3_swarm.argparsing import parse_key_values
from sb3_swarm.train import build_parser


def test_values_are_yaml_never_evaluated():
    values = parse_key_values(["max_cycles:30", "learning_rate:1e-3", "reward_mode:utility",
                               "net_arch:[64, 64]", "flag:true", "callback:None",
                               "policy_kwargs:__import__('os').getcwd()"], "-params")
    assert values == {"max_cycles": 30, "learning_rate": 1e-3, "reward_mode": "utility",
                      "net_arch": [64, 64], "flag": True, "callback": None,
                      "policy_kwargs": "__import__('os').getcwd()"}


@pytest.mark.parametrize("item", ["max_cycles", ":30"])
def test_an_item_without_key_and_value_names_the_option(item):
    with pytest.raises(ValueError, match="--env-kwargs expects key:value"):
        parse_key_values([item], "--env-kwargs")


def test_train_reads_its_dict_options_the_same_way(capsys):
    args = build_parser().parse_args(["--algo", "qmix", "-params", "learning_rate:5e-4",
                                      "--env-kwargs", "max_cycles:20"])
    assert args.hyperparams == {"learning_rate": 5e-4} and args.env_kwargs == {"max_cycles": 20}
    with pytest.raises(SystemExit):
        build_parser().parse_args(["-params", "learning_rate"])
    assert "-params expects key:value" in capsys.readouterr().err
