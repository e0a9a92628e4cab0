"""The shared evaluator: roll out any actor on songs and score it with the key-press metric."""

from __future__ import annotations

import re
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from rp1m_bench.actors import FLOORS, make_actor
from rp1m_bench.env import EnvConfig
from rp1m_bench.errors import Rp1mError
from rp1m_bench.evaluation.metrics import rollout_metrics
from rp1m_bench.music import load_song
from rp1m_bench.music.splits import split_songs
from rp1m_bench.parallel import fan_out
from rp1m_bench.play import Actor, episode_seed, rollout, worker_env
from rp1m_bench.progress import progress_bar

METRIC_KEYS = (
    "precision", "recall", "f1", "sustain_precision", "sustain_recall", "sustain_f1",
    "onset_precision", "onset_recall", "onset_f1",
)
SPLITS = {"in_distribution": "id", "out_of_distribution": "ood"}  # results key -> split name
# what a submission reports per split and per song, and verification re-measures
SUBMITTED_METRICS = ("precision", "recall", "f1", "onset_precision", "onset_recall", "onset_f1")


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
    # control steps simulated: the env's own (those not adopted from the actor's search) and the
    # actor's one-step simulations (an actor's `simulated_steps`); a cost no machine's speed changes
    simulated_steps: int = 0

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
            simulated_steps=self.simulated_steps,
        )
        if self.error:
            out["error"] = self.error
        return out

    @classmethod
    def from_json(cls, data: dict) -> "SongResult":
        """The result `to_json` wrote (its CPU seconds rounded to the millisecond)."""
        return cls(data["song"], data["seed"], {k: data[k] for k in METRIC_KEYS if k in data}, data["steps"],
                   data["nonfinite_actions"], data["clipped_actions"], data["cpu_seconds"], data.get("error"),
                   data.get("simulated_steps", 0))


def evaluate_song(
    actor_spec: str | Actor,
    song_id: str,
    seed: int = 0,
    config: EnvConfig | None = None,
    midi_dir: Path | None = None,
) -> SongResult:
    """Returns one song's result; any failure is recorded in it rather than raised."""
    seed_of_episode = episode_seed(seed, song_id)
    try:
        env = worker_env(config)
        env.set_song(load_song(song_id, midi_dir=midi_dir))
        actor = make_actor(actor_spec) if isinstance(actor_spec, str) else actor_spec
        start = time.process_time()
        episode = rollout(env, actor, seed_of_episode)
        cpu = time.process_time() - start
        simulated = len(episode.actions) - env.adopted_steps + getattr(actor, "simulated_steps", 0)
        return SongResult(
            song_id, seed_of_episode, rollout_metrics(episode), env.song.n_steps,
            episode.nonfinite_actions, episode.clipped_actions, cpu, simulated_steps=simulated,
        )
    except Rp1mError as exc:
        return SongResult(song_id, seed_of_episode, error=str(exc))
    except Exception as exc:  # one broken song or actor must not end a hundred-song run
        detail = traceback.format_exception_only(type(exc), exc)[-1].strip()
        return SongResult(song_id, seed_of_episode, error=f"{song_id}: {detail}")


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
    ray_address: str | None = None,
) -> list[SongResult]:
    """Returns per-song results (in the order of `song_ids`), spread over worker processes or
    Ray tasks (`parallel.fan_out`)."""
    tasks = {s: (actor_spec, s, seed, config, midi_dir) for s in song_ids}
    results: dict[str, SongResult] = {}
    with progress_bar(progress, f"eval {actor_spec}", len(song_ids)) as advance:
        for song_id, result in fan_out(evaluate_song, tasks, workers, ray_address):
            if isinstance(result, Exception):  # the worker itself died
                result = SongResult(song_id, episode_seed(seed, song_id), error=f"{song_id}: {result}")
            results[song_id] = result
            advance()
    return [results[s] for s in song_ids]


def check_inference(inference: str | None) -> str | None:
    """Returns a diffusion inference mode — None (the checkpoint's own), ddpm, or ddim-N — or raises naming it."""
    if inference is not None and not re.fullmatch(r"ddpm|ddim-[1-9][0-9]*", inference):
        raise Rp1mError(f"inference {inference!r}: expected ddpm or ddim-N (N >= 1 denoising steps)")
    return inference


def policy_actor_spec(checkpoint: Path, inference: str | None) -> str:
    """Returns the actor spec of a policy checkpoint acting with `inference` (None, ddpm, ddim-N)."""
    if check_inference(inference) is None:
        return f"policy:{checkpoint}"
    if inference == "ddpm":
        return f"policy:{checkpoint},inference=ddpm"
    return f"policy:{checkpoint},inference=ddim,steps={int(inference.split('-')[1])}"


def score_splits(checkpoint: Path, inference: str | None, seed: int, workers: int | None,
                 progress: bool = False, ray_address: str | None = None) -> dict:
    """Returns a policy checkpoint's per-song and mean scores on the in- and out-of-distribution
    splits (the results block of a leaderboard submission); raises when a song fails."""
    return score_actor(policy_actor_spec(checkpoint, inference), seed, workers, progress, ray_address)


def score_actor(actor: str, seed: int, workers: int | None, progress: bool = False,
                ray_address: str | None = None) -> dict:
    """Returns an actor's per-song and mean scores on the in- and out-of-distribution splits;
    raises when a song fails."""
    results = {}
    for key, split in SPLITS.items():
        scored = evaluate(actor, split_songs(split), seed=seed, workers=workers, progress=progress,
                          ray_address=ray_address)
        failed = [r for r in scored if r.error]
        if failed:
            raise Rp1mError(f"evaluating {actor} failed on {failed[0].song}: {failed[0].error}")
        means = mean_metrics(scored)
        results[key] = {
            **{k: means[k] for k in SUBMITTED_METRICS},
            "songs": [{"song": r.song, **{k: r.metrics[k] for k in SUBMITTED_METRICS}} for r in scored],
        }
    return results


def evaluation_report(
    actor: str,
    split: str = "id",
    subset: int | None = None,
    song_ids: list[str] | None = None,
    seed: int = 0,
    workers: int | None = None,
    floors: bool = True,
    midi_dir: Path | None = None,
    config=None,
    progress: bool = True,
    ray_address: str | None = None,
) -> dict:
    """Returns the JSON-ready report of `actor` (and the none/random floors) on a split or on
    `song_ids`: per-song results, means and errors (`rp1m-bench eval`)."""
    make_actor(actor)  # an unknown actor fails here, before any worker starts
    ids = song_ids or split_songs(split, subset)

    def one(spec: str) -> dict:
        results = evaluate(spec, ids, seed, config, workers, midi_dir, progress, ray_address)
        return {
            "mean": mean_metrics(results),
            "songs": [r.to_json() for r in results],
            "errors": {r.song: r.error for r in results if r.error},
        }

    report = {"actor": actor, "split": None if song_ids else split, "subset": subset, "seed": seed}
    report.update(one(actor))
    if floors:
        report["floors"] = {f: one(f) for f in FLOORS if f != actor}
    return report
