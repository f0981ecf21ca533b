"""SB3's ``net_arch`` for the project's policies: the one translation into widths and depths.

Every network of a project policy is a :class:`~sb3_swarm.common.torch_layers.ResidualMLP`:
an input layer to ``hidden`` units, then ``n_hidden`` normalised hidden layers of that one
width (the input layer's output is the first; ``n_hidden - 1`` residual blocks follow). So
SB3's ``net_arch=[128, 128]`` (two hidden layers of 128 units) is ``hidden=128, n_hidden=2``,
exactly the same network, and a list of unequal widths has no residual counterpart.

The forms, as SB3's (``stable_baselines3.common.torch_layers.get_actor_critic_arch`` for
DDPG/TD3/SAC, ``MlpExtractor`` for PPO):

- a list, ``[width] * depth``: what ``hidden`` and ``n_hidden`` set (the critic, or the only
  network, and the depth of the actor; a per-task actor keeps its own width,
  ``actor_hidden``, as with ``hidden``);
- a dict, for policies with an actor and a critic: ``pi`` the actor's list and ``qf`` (the
  off-policy actor-critics, LIA_MADDPG and MAAC) or ``vf`` (MAPPO) the critic's. A key left
  out keeps its default.

``hidden`` / ``n_hidden`` / ``actor_hidden`` keep working (saved zips and older yamls); a
policy given ``net_arch`` stores the widths and depths it resolves to, so its zip loads with
either.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

#: ``hidden`` and ``n_hidden`` where neither they nor ``net_arch`` is given (the paper: 2 x 128).
DEFAULT_HIDDEN, DEFAULT_N_HIDDEN = 128, 2
ACTOR_KEY = "pi"


@dataclass(frozen=True)
class NetworkSizes:
    """Widths and depths of a policy's networks.

    ``hidden`` / ``n_hidden``: the critic (value head), or the policy's only network;
    ``actor_hidden`` / ``actor_n_hidden``: the actor's, ``None`` where the policy's own
    default applies (``actor_n_hidden=None``: ``n_hidden``).
    """

    hidden: int
    n_hidden: int
    actor_hidden: int | None = None
    actor_n_hidden: int | None = None

    @property
    def actor_depth(self) -> int:
        return self.n_hidden if self.actor_n_hidden is None else self.actor_n_hidden


def residual_size(layers: Any, where: str = "net_arch") -> tuple[int, int]:
    """``(width, depth)`` of a residual MLP from one SB3 layer list, e.g. ``[64, 64] -> (64, 2)``.

    Raises :class:`ValueError` (naming ``where``) for an empty list, non-positive or
    non-integer widths, and unequal widths (a residual MLP has one width).
    """
    if isinstance(layers, (str, bytes)) or not isinstance(layers, Sequence):
        raise ValueError(f"{where}={layers!r}: must be a list of layer widths, e.g. [128, 128]")
    widths = list(layers)
    if not widths:
        raise ValueError(f"{where}=[]: the residual networks need at least one hidden layer")
    if not all(isinstance(w, int) and not isinstance(w, bool) and w > 0 for w in widths):
        raise ValueError(f"{where}={layers!r}: layer widths must be positive integers")
    if len(set(widths)) > 1:
        raise ValueError(f"{where}={layers!r}: the residual networks have one width for every "
                         f"hidden layer, so the widths must be equal (e.g. [{widths[0]}] * "
                         f"{len(widths)}); give the actor and the critic their own with a dict")
    return widths[0], len(widths)


def resolve_net_arch(net_arch: Any = None, *, critic_key: str | None, policy: str,
                     hidden: int | None = None, n_hidden: int | None = None,
                     actor_hidden: int | None = None, actor_n_hidden: int | None = None,
                     default_hidden: int = DEFAULT_HIDDEN,
                     default_n_hidden: int = DEFAULT_N_HIDDEN) -> NetworkSizes:
    """The :class:`NetworkSizes` of a policy given ``net_arch`` or the older keywords.

    Parameters
    ----------
    net_arch
        SB3's list, or a dict ``{"pi": [...], critic_key: [...]}``; ``None``: the keywords.
    critic_key
        ``"qf"`` (off-policy actor-critic), ``"vf"`` (on-policy); ``None``: the policy has
        one network, so only the list form.
    policy
        The policy's name, for the error messages.
    hidden, n_hidden, actor_hidden, actor_n_hidden
        The older keywords (``None``: not given); ``net_arch`` sets the same sizes, so it is
        refused together with the ones it sets.
    """
    if net_arch is None:
        return NetworkSizes(default_hidden if hidden is None else hidden,
                            default_n_hidden if n_hidden is None else n_hidden,
                            actor_hidden, actor_n_hidden)
    given = {"hidden": hidden, "n_hidden": n_hidden, "actor_hidden": actor_hidden,
             "actor_n_hidden": actor_n_hidden}
    if isinstance(net_arch, Mapping):
        if critic_key is None:
            raise ValueError(f"net_arch={dict(net_arch)!r}: {policy} has one network, so net_arch "
                             "is a list of layer widths (e.g. [128, 128]), not a dict")
        known = (ACTOR_KEY, critic_key)
        unknown = sorted(set(net_arch) - set(known), key=str)
        if unknown:
            raise ValueError(f"net_arch: unknown key(s) {unknown} for {policy}; the keys are "
                             f"{known[0]!r} (actor) and {known[1]!r} (critic)")
        sets = ({"actor_hidden", "actor_n_hidden"} if ACTOR_KEY in net_arch else set()) | \
            ({"hidden", "n_hidden"} if critic_key in net_arch else set())
    else:
        sets = {"hidden", "n_hidden"}
    clash = sorted(name for name in sets if given[name] is not None)
    if clash:
        raise ValueError(f"net_arch={net_arch!r} and {', '.join(clash)} both set the same "
                         f"network sizes of {policy}: give one of them")
    if not isinstance(net_arch, Mapping):
        width, depth = residual_size(net_arch)
        return NetworkSizes(width, depth, actor_hidden, actor_n_hidden)
    sizes = {"hidden": default_hidden, "n_hidden": default_n_hidden, "actor_hidden": actor_hidden,
             "actor_n_hidden": actor_n_hidden}
    if critic_key in net_arch:
        sizes["hidden"], sizes["n_hidden"] = residual_size(net_arch[critic_key],
                                                           f"net_arch[{critic_key!r}]")
    if ACTOR_KEY in net_arch:
        sizes["actor_hidden"], sizes["actor_n_hidden"] = residual_size(net_arch[ACTOR_KEY],
                                                                       f"net_arch[{ACTOR_KEY!r}]")
    return NetworkSizes(**sizes)
