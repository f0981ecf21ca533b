"""Heuristic names -> policies, with ``name:option=value`` options (e.g. ``cbaa:rounds=3``).

``LADDER`` is the yardstick every table shows, weakest to strongest (docs/design.md §5).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from sb3_swarm.heuristics.auction import CBAAPolicy, LocalAuctionPolicy
from sb3_swarm.heuristics.policies import GreedyPolicy, OraclePolicy, RandomPolicy
from sb3_swarm.heuristics.price_auction import PriceAuctionPolicy

LADDER = ("random", "greedy", "greedy_utility", "local_auction", "cbaa", "oracle")

#: name -> (factory, {option: type})
HEURISTIC_FACTORIES: dict[str, tuple[Callable[..., Any], dict[str, type]]] = {
    "random": (RandomPolicy, {}),
    "greedy": (lambda: GreedyPolicy("paper"), {}),
    "greedy_utility": (lambda: GreedyPolicy("utility"), {}),
    "local_auction": (LocalAuctionPolicy, {}),
    "cbaa": (CBAAPolicy, {"rounds": int}),
    "price_auction": (PriceAuctionPolicy, {"rounds": int, "epsilon": float}),
    "oracle": (OraclePolicy, {}),
}
HEURISTICS = tuple(HEURISTIC_FACTORIES)


def is_heuristic(spec: str) -> bool:
    """Whether ``spec`` names a heuristic (with or without options)."""
    return spec.partition(":")[0] in HEURISTIC_FACTORIES


def make_heuristic(spec: str):
    """The policy of ``name`` or ``name:option=value,option=value``.

    Raises ``ValueError`` naming the method and the option for an unknown heuristic, an
    unknown option, or a value of the wrong type or range.
    """
    name, _, options_text = spec.partition(":")
    if name not in HEURISTIC_FACTORIES:
        raise ValueError(f"unknown heuristic {name!r}: use one of {list(HEURISTICS)}")
    factory, option_types = HEURISTIC_FACTORIES[name]
    options: dict[str, Any] = {}
    for item in filter(None, options_text.split(",")):
        key, equals, value = item.partition("=")
        if key not in option_types:
            known = ", ".join(option_types) or "none"
            raise ValueError(f"{name} has no option {key!r} (its options: {known})")
        if not equals or not value:
            raise ValueError(f"{name}: option {key!r} needs a value, as in {name}:{key}=3")
        try:
            options[key] = option_types[key](value)
        except ValueError:
            raise ValueError(f"{name}: option {key}={value!r} must be "
                             f"{option_types[key].__name__}") from None
    return factory(**options)
