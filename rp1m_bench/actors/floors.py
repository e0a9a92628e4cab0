"""The floor actors (do nothing, act at random) and a push: random steps inside another actor."""

from __future__ import annotations

import numpy as np

from rp1m_bench.play import Actor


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
