"""The floor actors (do nothing, act at random), and actors that execute something other than an
expert's action while keeping the expert's as the label: a push (random steps mid-song), DART
(noise on every executed action) and DAgger's mixture (a learner acting on some steps)."""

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


class DartActor:
    """Another actor with Gaussian noise on what is executed (DART, Laskey et al. 2017): each step
    the wrapped actor chooses a clean action, which becomes `label` (the dataset's `action`), and
    clean + N(0, noise² · range²) on the hand actuators is executed (the sustain pedal stays clean).
    The actor is told what was executed (`executed`), so that an expert's servo observer follows
    the state it really reaches."""

    name = "dart"

    def __init__(self, actor: Actor, noise: float) -> None:
        if noise < 0:
            raise ValueError(f"DART noise must be >= 0, got {noise}")
        self.actor, self.noise = actor, noise
        self.label: np.ndarray | None = None

    def reset(self, env, seed: int) -> None:
        self.actor.reset(env, seed)
        spec = env.action_spec()
        self._low, self._high = spec.minimum, spec.maximum
        self._span = (spec.maximum - spec.minimum) * (np.arange(len(spec.minimum)) < len(spec.minimum) - 1)
        self._rng = np.random.default_rng([seed, 0xDA27])  # a stream of its own, apart from the actor's
        self.label = None

    def act(self, observation: np.ndarray) -> np.ndarray:
        clean = np.asarray(self.actor.act(observation), dtype=np.float64)
        self.label = clean
        executed = np.clip(clean + self._rng.normal(0.0, self.noise, len(clean)) * self._span, self._low, self._high)
        if hasattr(self.actor, "executed"):
            self.actor.executed(executed)
        return executed


class MixtureActor:
    """DAgger's β-mixture: each step the expert and the learner both act on the observation; the
    expert's action is executed with probability β, the learner's otherwise, and the expert's is
    the label. The expert is told what was executed, so that its servo observer follows the state
    the mixture really reaches."""

    name = "mixture"

    def __init__(self, expert: Actor, learner: Actor, beta: float) -> None:
        if not 0 <= beta <= 1:
            raise ValueError(f"beta is the share of steps the expert executes, in [0, 1]; got {beta}")
        self.expert, self.learner, self.beta = expert, learner, beta
        self.label: np.ndarray | None = None

    def reset(self, env, seed: int) -> None:
        self.expert.reset(env, seed)
        self.learner.reset(env, seed)
        self._rng = np.random.default_rng([seed, 0xDA66])
        self.label = None

    def act(self, observation: np.ndarray) -> np.ndarray:
        ours = np.asarray(self.expert.act(observation), dtype=np.float64)
        theirs = np.asarray(self.learner.act(observation), dtype=np.float64)
        self.label = ours
        executed = ours if self._rng.random() < self.beta else theirs
        if hasattr(self.expert, "executed"):
            self.expert.executed(executed)
        return executed
