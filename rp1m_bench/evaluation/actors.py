"""The one actor interface that collection and evaluation use, and the floor actors.

An actor spec is a string, so that it can be sent to worker processes: `none`, `random`,
`expert[:noise=F]` (the training-free expert), and, as later stages register them,
`specialist:PATH`, `policy:DIR`, `lerobot:DIR` (a lerobot-train checkpoint).
"""

from __future__ import annotations

from typing import Callable, Protocol

import numpy as np

from rp1m_bench.errors import ActorError


class Actor(Protocol):
    """Maps observations to 39-dim actions, one song at a time."""

    name: str

    def reset(self, env, seed: int) -> None:
        """Prepares for a new episode of `env` (a PianoEnv, already reset)."""

    def act(self, observation: np.ndarray) -> np.ndarray:
        """Returns the action for this observation."""


class NoneActor:
    """Presses nothing: holds the initial pose, sustain up. Scores the share of silent steps."""

    name = "none"

    def reset(self, env, seed: int) -> None:
        self._action = env.hold_action()

    def act(self, observation: np.ndarray) -> np.ndarray:
        return self._action


class RandomActor:
    """Uniformly random actions within the action bounds, reproducible from the seed."""

    name = "random"

    def reset(self, env, seed: int) -> None:
        spec = env.action_spec()
        self._low, self._high = spec.minimum, spec.maximum
        self._rng = np.random.default_rng(seed)

    def act(self, observation: np.ndarray) -> np.ndarray:
        return self._rng.uniform(self._low, self._high)


class PushedActor:
    """Another actor, with `length` steps of uniformly random actions executed from step `start`:
    a push off the song, to see how the actor plays on from where it lands. The actor is still
    asked every step and, if it has `executed(action)`, told what was executed instead."""

    name = "pushed"

    def __init__(self, actor: Actor, start: int, length: int) -> None:
        self.actor, self.start, self.length = actor, start, length

    def reset(self, env, seed: int) -> None:
        self._env, self._rng = env, np.random.default_rng(seed)
        self.actor.reset(env, seed)
        spec = env.action_spec()
        self._low, self._high = spec.minimum, spec.maximum

    def act(self, observation: np.ndarray) -> np.ndarray:
        own = self.actor.act(observation)
        if not self.start <= self._env.step_index < self.start + self.length:
            return own
        action = self._rng.uniform(self._low, self._high)
        if hasattr(self.actor, "executed"):
            self.actor.executed(action)
        return action


def _expert(arg: str) -> Actor:
    """`expert` or `expert:noise=0.02`: the training-free planned expert."""
    from rp1m_bench.experts import PlannedExpert

    options = dict(item.split("=", 1) for item in arg.split(",") if item)
    known = ("noise", "horizon", "search", "budget", "cache")
    unknown = set(options) - set(known)
    if unknown:
        raise ActorError(f"expert options are {', '.join(k + '=' for k in known)}; got {sorted(unknown)}")
    return PlannedExpert(
        horizon=int(options.get("horizon", 3)), noise=float(options.get("noise", 0.0)),
        search=options.get("search", "gated"),
        budget=int(options.get("budget", 8)), cache=options.get("cache", "disk"),
    )


def _specialist(arg: str) -> Actor:
    """`specialist:PATH`: a trained DroQ specialist (the folder `specialist train --out` wrote)."""
    if not arg:
        raise ActorError("specialist actors need a path: --actor specialist:runs/twinkle")
    from rp1m_bench.experts.droq.train import SpecialistActor

    return SpecialistActor(arg)


def _policy(arg: str) -> Actor:
    """`policy:DIR[,inference=ddim,steps=10]`: a policy trained by `rp1m-bench train`."""
    from rp1m_bench.train.actor import make_policy_actor

    return make_policy_actor(arg)


def _lerobot(arg: str) -> Actor:
    """`lerobot:DIR[,inference=ddim,steps=10]`: a checkpoint `lerobot-train` wrote (its
    pretrained_model folder, a checkpoints/<step> folder above it, or the output_dir)."""
    from rp1m_bench.evaluation.lerobot_actor import make_lerobot_actor

    return make_lerobot_actor(arg)


ActorFactory = Callable[[str], Actor]
_REGISTRY: dict[str, ActorFactory] = {
    "none": lambda arg: NoneActor(),
    "random": lambda arg: RandomActor(),
    "expert": _expert,
    "specialist": _specialist,
    "policy": _policy,
    "lerobot": _lerobot,
}
FLOORS = ("none", "random")


def register_actor(kind: str, factory: ActorFactory) -> None:
    """Makes `kind` or `kind:ARG` specs build actors with factory(ARG)."""
    _REGISTRY[kind] = factory


def make_actor(spec: str) -> Actor:
    """Returns the actor a spec names; raises ActorError listing the known kinds otherwise."""
    kind, _, arg = spec.partition(":")
    if kind not in _REGISTRY:
        raise ActorError(f"unknown actor {spec!r}; known kinds: {sorted(_REGISTRY)}")
    return _REGISTRY[kind](arg)
