"""Every actor, registered by spec string: `none`, `random`, `expert[:OPTIONS]`,
`specialist:PATH`, `policy:DIR[,OPTIONS]` and `lerobot:DIR[,OPTIONS]`.

A spec is a string, so that it can be sent to worker processes; `make_actor` builds the actor it
names (the module of each kind is imported only then: torch and lerobot are slow to import, and
`none` should not pay for them), `register_actor` adds a kind.
"""

from __future__ import annotations

from typing import Callable

from rp1m_bench.actors.simple import DartActor, MixtureActor, NoneActor, PushedActor, RandomActor
from rp1m_bench.errors import ActorError
from rp1m_bench.play import Actor

ActorFactory = Callable[[str], Actor]
FLOORS = ("none", "random")  # the do-nothing and random floors every table shows


def _expert(arg: str) -> Actor:
    from rp1m_bench.actors.expert import make_expert_actor

    return make_expert_actor(arg)


def _specialist(arg: str) -> Actor:
    from rp1m_bench.actors.specialist import make_specialist_actor

    return make_specialist_actor(arg)


def _policy(arg: str) -> Actor:
    from rp1m_bench.actors.policy import make_policy_actor

    return make_policy_actor(arg)


def _lerobot(arg: str) -> Actor:
    from rp1m_bench.actors.lerobot import make_lerobot_actor

    return make_lerobot_actor(arg)


_REGISTRY: dict[str, ActorFactory] = {
    "none": lambda arg: NoneActor(),
    "random": lambda arg: RandomActor(),
    "expert": _expert,
    "specialist": _specialist,
    "policy": _policy,
    "lerobot": _lerobot,
}


def register_actor(kind: str, factory: ActorFactory) -> None:
    """Makes `kind` or `kind:ARG` specs build actors with factory(ARG)."""
    _REGISTRY[kind] = factory


def make_actor(spec: str) -> Actor:
    """Returns the actor a spec names; raises ActorError listing the known kinds otherwise."""
    kind, _, arg = spec.partition(":")
    if kind not in _REGISTRY:
        raise ActorError(f"unknown actor {spec!r}; known kinds: {sorted(_REGISTRY)}")
    return _REGISTRY[kind](arg)


__all__ = ["FLOORS", "Actor", "ActorFactory", "DartActor", "MixtureActor", "NoneActor", "PushedActor", "RandomActor", "make_actor",
           "register_actor"]
