"""The shared evaluator: roll out any actor on songs and score it with the key-press metric."""

from __future__ import annotations

import multiprocessing
import os
import time
import traceback
import zlib
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from rp1m_bench.env import EnvConfig, PianoEnv
from rp1m_bench.errors import Rp1mError
from rp1m_bench.progress import progress_bar
from rp1m_bench.evaluation import metrics
from rp1m_bench.evaluation.actors import Actor, make_actor
from rp1m_bench.music import Song, load_song

METRIC_KEYS = (
    "precision", "recall", "f1", "sustain_precision", "sustain_recall", "sustain_f1",
    "onset_precision", "onset_recall", "onset_f1",
)


def song_seed(seed: int, song_id: str) -> int:
    """Returns the episode seed of a song: fixed by the run's seed and the song id."""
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

    def metrics(self) -> dict[str, float]:
        """Returns the episode's key-press, sustain and onset metrics."""
        return metrics.episode_metrics(
            self.pressed, self.song.notes, self.sustain, self.song.sustain, self.song.control_timestep
        )


def rollout(env: PianoEnv, actor: Actor, seed: int, keep_observations: bool = False,
            on_step: Callable[[PianoEnv, int], None] | None = None, max_steps: int | None = None) -> Rollout:
    """Returns the episode of `actor` on the env's song (see `_rollout`), on one BLAS thread.

    Everything per step is small linear algebra, which extra BLAS threads only slow down.
    `on_step(env, t)` runs after each step (rendering uses it); `max_steps` stops early.
    """
    from threadpoolctl import threadpool_limits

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
    pressed = np.zeros((steps, 88), dtype=bool)
    sustain = np.zeros(steps, dtype=bool)
    rewards = np.zeros(steps)
    fingering = np.full((steps, 10), -1, dtype=np.int64)
    observations = np.zeros((steps, len(ts.observation)), dtype=np.float32) if keep_observations else None
    previous = env.hold_action()
    nonfinite = clipped = 0
    for t in range(steps):
        if observations is not None:
            observations[t] = ts.observation
        action = np.array(actor.act(ts.observation), dtype=np.float64, copy=True)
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
    return Rollout(song, seed, actions, pressed, sustain, rewards, fingering, observations, nonfinite, clipped)


@dataclass
class SongResult:
    """One song's scores, or the error that stopped it."""

    song: str
    seed: int
    metrics: dict[str, float] = field(default_factory=dict)
    steps: int = 0
    nonfinite_actions: int = 0
    clipped_actions: int = 0
    cpu_seconds: float = 0.0  # actor + simulation, in the worker process
    error: str | None = None

    @property
    def flagged(self) -> bool:
        """Returns True when the actor's actions had to be repaired, or the song failed."""
        return self.error is not None or self.nonfinite_actions > 0 or self.clipped_actions > 0

    def to_json(self) -> dict:
        out = {"song": self.song, "seed": self.seed, "steps": self.steps, **self.metrics}
        out.update(
            flagged=self.flagged,
            nonfinite_actions=self.nonfinite_actions,
            clipped_actions=self.clipped_actions,
            cpu_seconds=round(self.cpu_seconds, 3),
        )
        if self.error:
            out["error"] = self.error
        return out


_WORKER_ENVS: dict = {}


def worker_env(config: EnvConfig | None = None) -> PianoEnv:
    """Returns this process's environment for `config`, built once (building costs ~1.7 s)."""
    config = config or EnvConfig()
    if config not in _WORKER_ENVS:
        _WORKER_ENVS[config] = PianoEnv(config=config)
    return _WORKER_ENVS[config]


def evaluate_song(
    actor_spec: str | Actor,
    song_id: str,
    seed: int = 0,
    config: EnvConfig | None = None,
    midi_dir: Path | None = None,
) -> SongResult:
    """Returns one song's result; any failure is recorded in it rather than raised."""
    episode_seed = song_seed(seed, song_id)
    try:
        env = worker_env(config)
        env.set_song(load_song(song_id, midi_dir=midi_dir))
        actor = make_actor(actor_spec) if isinstance(actor_spec, str) else actor_spec
        start = time.process_time()
        episode = rollout(env, actor, episode_seed)
        cpu = time.process_time() - start
        return SongResult(
            song_id, episode_seed, episode.metrics(), env.song.n_steps,
            episode.nonfinite_actions, episode.clipped_actions, cpu,
        )
    except Rp1mError as exc:
        return SongResult(song_id, episode_seed, error=str(exc))
    except Exception as exc:  # one broken song or actor must not end a hundred-song run
        detail = traceback.format_exception_only(type(exc), exc)[-1].strip()
        return SongResult(song_id, episode_seed, error=f"{song_id}: {detail}")


def mean_metrics(results: list[SongResult]) -> dict[str, float]:
    """Returns the mean of each metric over the songs that were scored."""
    scored = [r.metrics for r in results if r.error is None]
    return {k: float(np.mean([m[k] for m in scored])) for k in METRIC_KEYS} if scored else {}


def evaluate(
    actor_spec: str,
    song_ids: list[str],
    seed: int = 0,
    config: EnvConfig | None = None,
    workers: int | None = None,
    midi_dir: Path | None = None,
    progress: bool = True,
) -> list[SongResult]:
    """Returns per-song results (in the order of `song_ids`), spread over worker processes."""
    workers = min(workers or os.cpu_count() or 1, len(song_ids))
    results: dict[str, SongResult] = {}
    with progress_bar(progress, f"eval {actor_spec}", len(song_ids)) as advance:
        if workers <= 1:
            for song_id in song_ids:
                results[song_id] = evaluate_song(actor_spec, song_id, seed, config, midi_dir)
                advance()
        else:
            # one BLAS thread per worker: the workers already fill the cores
            for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
                os.environ.setdefault(var, "1")
            context = multiprocessing.get_context("spawn")
            with ProcessPoolExecutor(workers, mp_context=context) as pool:
                futures = {
                    pool.submit(evaluate_song, actor_spec, s, seed, config, midi_dir): s for s in song_ids
                }
                for future in as_completed(futures):
                    results[futures[future]] = future.result()
                    advance()
    return [results[s] for s in song_ids]
