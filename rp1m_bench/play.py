"""The playing layer: the actor protocol, one episode (`rollout`) and its seed, for every stage.

Collection, evaluation, training, DAgger, rendering and the specialist trainer all play songs
through this module; the actors themselves are registered in `rp1m_bench.actors`, and scoring an
episode is `rp1m_bench.evaluation`'s job.
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass
from typing import Callable, Protocol

import numpy as np
from threadpoolctl import threadpool_limits

from rp1m_bench.env import NUM_KEYS, EnvConfig, PianoEnv
from rp1m_bench.errors import Rp1mError
from rp1m_bench.music import Song


class Actor(Protocol):
    """Maps observations to 39-dim actions, one song at a time."""

    name: str

    def reset(self, env: PianoEnv, seed: int) -> None:
        """Prepares for a new episode of `env` (a PianoEnv, already reset)."""

    def act(self, observation: np.ndarray) -> np.ndarray:
        """Returns the action for this observation."""


def episode_seed(seed: int, song_id: str) -> int:
    """Returns the seed of an episode of `song_id`: fixed by the run's seed and the song id."""
    return zlib.crc32(f"{seed}:{song_id}".encode())


@dataclass
class Rollout:
    """One episode: what was done, what sounded, and what the reward saw."""

    song: Song
    seed: int
    actions: np.ndarray  # (T, 39) as executed, after sanitising
    pressed: np.ndarray  # (T, 88) bool key activations after each step
    sustain: np.ndarray  # (T,) bool
    rewards: np.ndarray  # (T,)
    fingering: np.ndarray  # (T, 10) key per finger, -1 for none
    observations: np.ndarray | None = None  # (T, 1144) the observation each action answered
    nonfinite_actions: int = 0  # steps where the actor returned NaN or inf
    clipped_actions: int = 0  # steps where it returned values outside the bounds
    # (T, 39) the action the actor itself chose, where it executed another (an actor with a
    # `label` after `act`: DART's clean expert action under executed noise); None otherwise
    labels: np.ndarray | None = None


_WORKER_ENVS: dict = {}


def worker_env(config: EnvConfig | None = None) -> PianoEnv:
    """Returns this process's environment for `config`, built once (building costs ~1.7 s)."""
    config = config or EnvConfig()
    if config not in _WORKER_ENVS:
        _WORKER_ENVS[config] = PianoEnv(config=config)
    return _WORKER_ENVS[config]


def rollout(env: PianoEnv, actor: Actor, seed: int, keep_observations: bool = False,
            on_step: Callable[[PianoEnv, int], None] | None = None, max_steps: int | None = None) -> Rollout:
    """Returns the episode of `actor` on the env's song (see `_rollout`), on one BLAS thread.

    Everything per step is small linear algebra, which extra BLAS threads only slow down.
    `on_step(env, t)` runs after each step (rendering uses it); `max_steps` stops early.
    """
    with threadpool_limits(limits=1):
        return _rollout(env, actor, seed, keep_observations, on_step, max_steps)


def _rollout(env: PianoEnv, actor: Actor, seed: int, keep_observations: bool, on_step=None,
             max_steps: int | None = None) -> Rollout:
    """Returns the episode of `actor` on the env's song; bad actions are repaired and counted.

    NaN entries take the previous action's value, and everything is clipped to the bounds, so an
    actor's numerical failure shows in the counts instead of crashing the run.
    """
    song = env.song
    spec = env.action_spec()
    low, high = spec.minimum, spec.maximum
    ts = env.reset(seed=seed)
    actor.reset(env, seed)
    steps = song.n_steps if max_steps is None else min(song.n_steps, max_steps)
    actions = np.zeros((steps, len(low)))
    pressed = np.zeros((steps, NUM_KEYS), dtype=bool)
    sustain = np.zeros(steps, dtype=bool)
    rewards = np.zeros(steps)
    fingering = np.full((steps, 10), -1, dtype=np.int64)
    observations = np.zeros((steps, len(ts.observation)), dtype=np.float32) if keep_observations else None
    previous = env.hold_action()
    nonfinite = clipped = 0
    labels = None
    for t in range(steps):
        if observations is not None:
            observations[t] = ts.observation
        action = np.array(actor.act(ts.observation), dtype=np.float64, copy=True)
        label = getattr(actor, "label", None)
        if label is not None:
            if labels is None:
                labels = np.zeros((steps, len(low)))
            labels[t] = np.clip(label, low, high)
        if action.shape != low.shape:
            raise Rp1mError(f"actor {actor.name!r} returned an action of shape {action.shape}, expected {low.shape}")
        nan = np.isnan(action)
        if nan.any() or np.isinf(action).any():
            nonfinite += 1
            action[nan] = previous[nan]
        bounded = np.clip(action, low, high)
        if not np.array_equal(bounded, action):
            clipped += 1
        ts = env.step(bounded)
        previous = bounded
        actions[t] = bounded
        pressed[t] = env.key_activation
        sustain[t] = env.sustain_activation
        rewards[t] = ts.reward
        fingering[t] = env.fingering
        if on_step is not None:
            on_step(env, t)
    return Rollout(song, seed, actions, pressed, sustain, rewards, fingering, observations, nonfinite, clipped,
                   labels)
