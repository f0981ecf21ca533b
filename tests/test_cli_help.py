"""Every ``sb3-swarm`` command's help: a description, each option's default, no internal markup."""

import argparse

import pytest

from sb3_swarm import enjoy, train
from sb3_swarm.argparsing import HelpFormatter
from sb3_swarm.cli import build_parser, main
from sb3_swarm.experiments import quickstart

COMMANDS = ["quickstart", "train", "enjoy", "evaluate", "render", "sweep", "report", "benchmark"]
INTERNAL = ("DESIGN", "``", ":mod:", ":class:", ":data:", "§")


def _parsers() -> dict[str, argparse.ArgumentParser]:
    top = build_parser()
    subparsers = next(a for a in top._actions if isinstance(a, argparse._SubParsersAction))
    own = {"quickstart": quickstart.build_parser(), "train": train.build_parser(),
           "enjoy": enjoy.build_parser()}
    return {"sb3-swarm": top, **{name: own.get(name, subparsers.choices[name])
                                 for name in COMMANDS}}


def test_every_command_is_listed():
    subparsers = next(a for a in build_parser()._actions
                      if isinstance(a, argparse._SubParsersAction))
    assert list(subparsers.choices) == COMMANDS
    assert all(action.help for action in subparsers._choices_actions)


@pytest.mark.parametrize("name", ["sb3-swarm", *COMMANDS])
def test_help_has_a_description_defaults_and_no_internal_references(name, capsys):
    parser = _parsers()[name]
    assert parser.description and len(parser.description) > 60, name
    formatter = HelpFormatter(parser.prog)
    for action in parser._actions:
        if isinstance(action, (argparse._HelpAction, argparse._SubParsersAction)):
            continue
        assert action.help, f"{name} {action.option_strings or action.dest}: no help"
        shown = formatter._get_help_string(action)
        if action.option_strings and not action.required:  # required: said so, or argparse's
            assert "default" in shown or "required" in shown, \
                f"{name} {action.option_strings}: no default in {shown!r}"
    argv = ["--help"] if name == "sb3-swarm" else [name, "--help"]
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert text.startswith("usage:") and parser.description.splitlines()[0] in text
    for marker in INTERNAL:
        assert marker not in text, f"{name} --help shows {marker!r}"


def test_evaluate_defaults_to_the_ladder():
    from sb3_swarm.heuristics import LADDER

    args = build_parser().parse_args(["evaluate"])
    assert args.methods == list(LADDER) and args.env == "N60-M10"


def test_usage_errors_are_one_line(capsys):
    assert main(["nosuchcommand"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "invalid choice" in err
    assert main(["enjoy", "--env", "N8-M2"]) == 2  # --algo missing
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "--algo" in err
