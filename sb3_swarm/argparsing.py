"""What every ``sb3-swarm`` command's parser shares: one-line errors, defaults in the help."""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from typing import Any, NoReturn

import yaml


class HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """Descriptions and examples kept as written; each option's default after its help.

    A default of ``None`` or ``False`` is not printed: such an option says in its own help
    what happens without it.
    """

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        default = action.default
        if (not action.option_strings or "default" in text or default is argparse.SUPPRESS
                or default is None or default is False):
            return text
        shown = " ".join(map(str, default)) if isinstance(default, (list, tuple)) else "%(default)s"
        return f"{text} (default: {shown})"


class OneLineParser(argparse.ArgumentParser):
    """An ArgumentParser whose usage errors are one line on stderr (exit status 2)."""

    def __init__(self, *args, **kwargs) -> None:
        kwargs.setdefault("formatter_class", HelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see --help)\n")


def parse_key_values(items: Sequence[str] | None, option: str) -> dict[str, Any]:
    """The one reader of ``key:value`` options (``--env-kwargs``, ``-params``): each value is
    read as yaml, never evaluated (``max_cycles:30``, ``reward_mode:utility``, ``lr:1e-3``,
    ``net_arch:[64,64]``, ``callback:None``); a string that reads as a number is one. ``ValueError`` names the
    option and the item that is not ``key:value``."""
    result = {}
    for item in items or []:
        key, sep, text = item.partition(":")
        if not sep or not key:
            raise ValueError(f"{option} expects key:value, got {item!r}")
        try:
            value = yaml.safe_load(text)
        except yaml.YAMLError:
            value = text
        if value == "None":  # Python's spelling, as rl_zoo3's users write it (yaml: null)
            value = None
        elif isinstance(value, str):  # yaml reads 1e-3 as a string
            try:
                value = float(value)
            except ValueError:
                pass
        result[key] = value
    return result


class KeyValues(argparse.Action):
    """An argparse action for ``nargs="+"`` ``key:value`` options (:func:`parse_key_values`)."""

    def __call__(self, parser, namespace, values, option_string=None):
        try:
            setattr(namespace, self.dest, parse_key_values(values, option_string))
        except ValueError as error:
            parser.error(str(error))
