"""Give a LIA_MAPPO zip the actor of an evolved LIA_MADDPG zip (benchmarks/RESULTS.md "Session 18").

python benchmarks/evolution/transfer_actor.py EVOLVED_LIA_MADDPG.zip LIA_MAPPO.zip OUT.zip

The shipped LIA_MADDPG and LIA_MAPPO imitation policies carry the same actor, and evolution
strategies read nothing but the actor (checked: ``evolve_model`` on both gives the same history
and actor), so evolving the LIA_MAPPO one is this copy. Refuses actors whose parameters differ
in name or shape.
"""

import sys

import torch as th

from sb3_swarm import LIA_MADDPG, LIA_MAPPO
from sb3_swarm.storage.files import atomic_save_model


def main() -> None:
    evolved_zip, target_zip, out = sys.argv[1:]
    evolved, target = LIA_MADDPG.load(evolved_zip), LIA_MAPPO.load(target_zip)
    source, dest = evolved.policy.actor.state_dict(), target.policy.actor.state_dict()
    shapes = {name: tuple(t.shape) for name, t in source.items()}
    if shapes != {name: tuple(t.shape) for name, t in dest.items()}:
        sys.exit(f"{evolved_zip} and {target_zip}: the actors' parameters differ in name or shape")
    moved = sorted(name for name in source if not th.equal(source[name], dest[name]))
    target.policy.actor.load_state_dict(source)
    atomic_save_model(target, out)
    print(f"{out}: the actor of {evolved_zip} (differs from {target_zip}'s in {moved})")


if __name__ == "__main__":
    main()
