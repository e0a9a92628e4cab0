"""`rp1m-bench collect`: expert rollouts of many songs into one LeRobotDataset, resumable.

Each song is collected by one worker into its own shard (a complete LeRobotDataset under
`<root>.shards/`), written in a temporary folder and renamed into place once finalized, so a shard
either exists whole or not at all. Finished shards are merged with lerobot's `aggregate_datasets`
into a temporary folder that replaces the dataset in one rename. A run killed at any point loses
only the songs in flight; the same command again skips the finished shards and completes (those
of the same MuJoCo release: a shard's name covers the release, so one dataset holds one physics).
"""

from __future__ import annotations

import hashlib
import json
import shutil
import time
import traceback
import uuid
from dataclasses import asdict, dataclass, field
from pathlib import Path

import mujoco
import numpy as np
from lerobot.datasets.aggregate import aggregate_datasets
from lerobot.utils.constants import HF_LEROBOT_HOME

from rp1m_bench import numerics
from rp1m_bench.actors import DartActor, MixtureActor, make_actor
from rp1m_bench.atomic import recover, staging, swap_in
from rp1m_bench.dataset import features as F
from rp1m_bench.dataset.writer import create_writer
from rp1m_bench.env.scene import PHYSICS_TIMESTEP
from rp1m_bench.errors import Rp1mError
from rp1m_bench.evaluation.metrics import rollout_metrics
from rp1m_bench.music import Song, load_song
from rp1m_bench.music.goals import RP1M
from rp1m_bench.music.splits import split_songs, subsets
from rp1m_bench.parallel import fan_out
from rp1m_bench.play import episode_seed, rollout, worker_env
from rp1m_bench.progress import progress_bar

DEFAULT_EXPERT = "expert:noise=0.01"  # one rollout a song, its own noise executed and recorded
DART_EXPERT = "expert"  # the default under DART: the noise is DART's, executed only; the labels are clean

COLLECTION_FILE = "meta/rp1m_collection.json"
SONGS_FILE = "meta/rp1m_songs.json"
_SHARD_MARK = "rp1m_shard.json"


def default_expert(dart_noise: float = 0.0) -> str:
    """Returns the expert `collect` uses when none is named: noise-free under DART (`dart_noise` > 0),
    so that the recorded `action` is the clean one, else DEFAULT_EXPERT."""
    return DART_EXPERT if dart_noise > 0 else DEFAULT_EXPERT


def default_root(repo_id: str = F.REPO_ID) -> Path:
    """Returns where `LeRobotDataset(repo_id)` looks: `$HF_LEROBOT_HOME/<repo_id>`."""
    return Path(HF_LEROBOT_HOME) / repo_id


def resolve_songs(spec: list[str] | None) -> list[str]:
    """Returns the song ids of `--songs`: a nested subset size, `all` (the whole pool), or ids."""
    spec = spec or [str(subsets()[0])]
    if len(spec) == 1 and spec[0].isdigit():
        return split_songs("train", int(spec[0]))
    if spec == ["all"]:
        return split_songs("train")
    return list(dict.fromkeys(spec))


@dataclass
class Request:
    """What a collection run was asked for; a dataset is complete when it holds exactly this."""

    songs: list[str]
    rollouts: int
    expert: str
    seed: int
    dart_noise: float = 0.0  # > 0: execute the expert's action plus this noise, record the clean one
    transpose: int = 0  # > 0: rollouts after the first play the song shifted by up to ± this many semitones
    learner: str | None = None  # DAgger: this actor executes on a share 1 - beta of the steps
    beta: float = 1.0
    dagger_round: int = -1  # -1: not a DAgger round
    numerics: str = "portable"  # `numerics.MODES`: the expert's arithmetic pinned to AVX2 paths, or the CPU's
    # own ("native": what a request recorded before the pin existed means)

    @classmethod
    def from_json(cls, request: dict) -> Request:
        """The request a collection recorded (one recorded before `numerics` existed was native)."""
        return cls(**{"numerics": "native", **request})

    def shard_name(self, song_id: str) -> str:
        perturbed = [self.dart_noise, self.transpose] if self.dart_noise or self.transpose else []
        if self.learner:
            perturbed += [self.learner, self.beta, self.dagger_round]
        pinned = [self.numerics] if self.numerics != "native" else []  # native: the names before the pin existed
        key = json.dumps([song_id, self.rollouts, self.expert, self.seed, *perturbed, mujoco.__version__, *pinned])
        safe = "".join(c if c.isalnum() else "_" for c in song_id)[:80]
        return f"{safe}-{hashlib.sha1(key.encode()).hexdigest()[:10]}"


@dataclass
class CollectResult:
    root: Path
    episodes: int = 0
    frames: int = 0
    collected: list[str] = field(default_factory=list)  # songs rolled out in this run
    reused: list[str] = field(default_factory=list)  # songs whose shard an earlier run finished
    errors: dict[str, str] = field(default_factory=dict)
    seconds: float = 0.0
    merge_seconds: float = 0.0  # of `seconds`, writing the shards into the one dataset at the end

    def to_json(self) -> dict:
        out = asdict(self)
        out["root"] = str(self.root)
        return out


def transposition(song: Song, rollout_index: int, limit: int, seed: int) -> int:
    """Returns the semitones rollout `rollout_index` of `song` is shifted by: none for the first
    rollout (so a collection with transposition holds the untransposed one too), else one of the
    shifts within ±limit that keep the song on the keys, drawn from the episode's seed."""
    if limit <= 0 or rollout_index == 0:
        return 0
    return int(np.random.default_rng([seed, 0x7A5]).choice(song.transpositions(limit)))


def collect_song(song_id: str, rollouts: int, expert: str, seed: int, shard: str,
                 midi_dir: str | None = None, dart_noise: float = 0.0, transpose: int = 0,
                 learner: str | None = None, beta: float = 1.0, dagger_round: int = -1,
                 learner_sha256: str = "", numerics_mode: str = "native") -> dict:
    """Rolls the expert out `rollouts` times on one song into the shard dataset `shard`.

    With `dart_noise` the expert's action plus that noise is executed and the clean action is the
    label (`DartActor`); with `transpose` later rollouts play the song shifted (`transposition`);
    with a `learner`, the learner executes on a share 1 - beta of the steps and the expert labels
    every state (`MixtureActor`, a DAgger round).
    Runs in a worker, which under `numerics_mode` "portable" must compute with the AVX2 pin
    (`numerics`; it refuses otherwise). The shard appears only when complete (under a temporary name).
    """
    final = Path(shard)
    if (final / _SHARD_MARK).exists():
        return json.loads((final / _SHARD_MARK).read_text())
    label = numerics.in_use()
    if numerics_mode == "portable" and numerics.pinnable() and not numerics.pinned(label):
        raise Rp1mError(f"{song_id}: the worker computes with {label}, not the AVX2 pin --numerics portable asks "
                        f"for (start it with {numerics.PORTABLE_ENV})")
    song = load_song(song_id, midi_dir=Path(midi_dir) if midi_dir else None)
    env = worker_env()
    actor = make_actor(expert)
    if dart_noise > 0:
        actor = DartActor(actor, dart_noise)
    if learner:
        actor = MixtureActor(actor, make_actor(learner), beta)
    tmp = final.parent / f".tmp-{final.name}-{uuid.uuid4().hex[:8]}"
    writer = create_writer(tmp)
    episodes = []
    start = time.process_time()
    for k in range(rollouts):
        seed_k = episode_seed(seed, f"{song_id}/{k}")
        shift = transposition(song, k, transpose, seed_k)
        env.set_song(song.transposed(shift))
        episode = rollout(env, actor, seed_k, keep_observations=True)
        m = rollout_metrics(episode)  # against the goals that were played
        meta = {
            "rp1m/song_id": song_id, "rp1m/piece": song.piece, "rp1m/chunk": song.chunk,
            "rp1m/expert": expert, "rp1m/seed": seed_k,
            "rp1m/precision": m["precision"], "rp1m/recall": m["recall"], "rp1m/f1": m["f1"],
            "rp1m/sustain_f1": m["sustain_f1"], "rp1m/onset_f1": m["onset_f1"],
            "rp1m/dart_noise": float(dart_noise), "rp1m/transpose": shift,
            "rp1m/dagger_round": int(dagger_round), "rp1m/beta": float(beta) if learner else 1.0,
            "rp1m/learner": learner_sha256 if learner else "", "rp1m/numerics": label,
        }
        labels = episode.actions if episode.labels is None else episode.labels
        arrays = F.episode_arrays(episode.observations, labels, episode.fingering, episode.rewards,
                                  executed=episode.actions)
        writer.write_episode(arrays, task=song_id, metadata=meta)
        episodes.append({k.removeprefix("rp1m/"): v for k, v in meta.items()})
    writer.finalize()
    mark = {"song": song_id, "frames": song.n_steps * rollouts, "episodes": episodes, "mujoco": mujoco.__version__,
            "numerics": label, "cpu_seconds": round(time.process_time() - start, 2)}
    (tmp / _SHARD_MARK).write_text(json.dumps(mark, indent=1))
    swap_in(tmp, final)  # no shard is there (a finished one returned above): one rename
    return mark


def _collect_song_safely(*args) -> dict:
    try:
        return collect_song(*args)
    except Rp1mError as exc:
        return {"error": str(exc)}
    except Exception as exc:  # one bad song must not end the run
        return {"error": f"{args[0]}: {traceback.format_exception_only(type(exc), exc)[-1].strip()}"}


def _prepare_root(root: Path) -> None:
    """Clears what a previous run or a failed Hub lookup left at `root`, or refuses a foreign folder."""
    recover(root)  # a merge killed midway, or between its two renames
    if not root.exists():
        return
    if not any(root.iterdir()):  # LeRobotDataset("rp1m") leaves an empty folder after a failed Hub call
        root.rmdir()
        return
    if not (root / COLLECTION_FILE).exists():
        raise Rp1mError(
            f"{root} exists and was not made by `rp1m-bench collect`; move it away or pass --root DIR"
        )


# Size of each merged data file. aggregate_datasets appends every shard to the open file by
# rewriting it, so the merge is quadratic in the file size: 150 shards took 305 s into lerobot's
# default 100 MB files and 63 s into 10 MB ones (8 files for 76k frames).
MERGED_FILE_MB = 10.0


def _is_complete(root: Path, request: Request) -> bool:
    try:
        info = json.loads((root / COLLECTION_FILE).read_text())
    except (OSError, ValueError):
        return False
    try:
        recorded = Request.from_json(info["request"])
    except (KeyError, TypeError):  # no request, or one with fields this code does not know
        return False
    return recorded == request and not info.get("errors")


def merge_datasets(sources: list[Path], root: Path, repo_id: str = F.REPO_ID,
                   files: dict[str, object] | None = None) -> None:
    """Writes the episodes of the RP1M datasets `sources`, in order, as one dataset at `root`,
    replacing it atomically (`atomic.swap_in`); `files` (name -> JSON-able) go into its meta/."""
    recover(root)
    tmp = staging(root)
    aggregate_datasets(repo_ids=[repo_id] * len(sources), aggr_repo_id=repo_id, roots=[Path(s) for s in sources],
                       aggr_root=tmp, data_files_size_in_mb=MERGED_FILE_MB)
    for name, content in (files or {}).items():
        (tmp / "meta" / name).write_text(json.dumps(content, indent=1))
    swap_in(tmp, root)


def _merge(shards: list[Path], root: Path, repo_id: str, request: Request, marks: list[dict],
           errors: dict[str, str]) -> None:
    info = {
        "request": asdict(request), "errors": errors,
        "episodes": sum(len(m["episodes"]) for m in marks), "frames": sum(m["frames"] for m in marks),
        "settings": {"control_timestep": RP1M.control_timestep, "physics_timestep": PHYSICS_TIMESTEP,
                     "stretch": RP1M.stretch, "lookahead": F.LOOKAHEAD, "chunk_steps": RP1M.chunk_steps,
                     "gravity_compensation": True, "mujoco": mujoco.__version__},
    }
    merge_datasets(shards, root, repo_id, {Path(COLLECTION_FILE).name: info, Path(SONGS_FILE).name: song_summary(marks)})


def song_summary(marks: list[dict]) -> dict[str, dict]:
    """Returns per-song F1 statistics of the episodes (mean, min, max, count), by song id."""
    out = {}
    for mark in marks:
        f1 = np.array([e["f1"] for e in mark["episodes"]])
        first = mark["episodes"][0]
        out[mark["song"]] = {
            "piece": first["piece"], "chunk": first["chunk"], "episodes": len(f1),
            "frames": mark["frames"], "f1_mean": float(f1.mean()), "f1_min": float(f1.min()),
            "f1_max": float(f1.max()),
            "sustain_f1_mean": float(np.mean([e["sustain_f1"] for e in mark["episodes"]])),
        }
    return out


def collect(songs: list[str], rollouts: int = 2, expert: str | None = None,
            root: Path | None = None, repo_id: str = F.REPO_ID, seed: int = 0,
            workers: int | None = None, ray_address: str | None = None,
            midi_dir: Path | None = None, progress: bool = True, dart_noise: float = 0.0,
            transpose: int = 0, learner: str | None = None, beta: float = 1.0, dagger_round: int = -1,
            learner_sha256: str = "", numerics_mode: str = "portable") -> CollectResult:
    """Collects `rollouts` expert episodes per song into the LeRobotDataset at `root`, resumably.

    `dart_noise` > 0: DART (the clean expert action is recorded as `action`, the executed noisy one
    as `executed_action`); with no `expert` named, `default_expert(dart_noise)`; `transpose` > 0:
    later rollouts shifted by up to ± that many semitones;
    `learner` (an actor spec): a DAgger round, the learner executing on a share 1 - `beta` of the steps
    (`learner_sha256` and `dagger_round` go into each episode's metadata);
    `numerics_mode` "portable" (the default) computes with the AVX2 pin where it applies, so that
    x86-64 CPUs with and without AVX-512 collect the same bytes (`numerics`), "native" with the CPU's own paths.
    """
    if rollouts < 1:
        raise Rp1mError(f"--rollouts must be at least 1, got {rollouts}")
    if not 0 <= dart_noise < 1:
        raise Rp1mError(f"--dart-noise is a fraction of each action's range in [0, 1), got {dart_noise}")
    if not 0 <= transpose <= 12:
        raise Rp1mError(f"--transpose is at most 12 semitones (one octave), got {transpose}")
    if not songs:
        raise Rp1mError("no songs to collect")
    numerics.check_mode(numerics_mode)
    expert = expert or default_expert(dart_noise)
    make_actor(expert)  # a bad expert spec fails here, once, not in every worker
    if learner:
        make_actor(learner)
    if not 0 <= beta <= 1:
        raise Rp1mError(f"beta is the share of steps the expert executes, in [0, 1]; got {beta}")
    started = time.perf_counter()
    root = Path(root) if root else default_root(repo_id)
    request = Request(list(songs), rollouts, expert, seed, float(dart_noise), int(transpose), learner,
                      float(beta), int(dagger_round), numerics_mode)
    result = CollectResult(root)
    _prepare_root(root)
    if _is_complete(root, request):
        info = json.loads((root / COLLECTION_FILE).read_text())
        result.episodes, result.frames, result.reused = info["episodes"], info["frames"], list(songs)
        result.seconds = time.perf_counter() - started  # the check itself: what the user waited
        return result
    shards_root = root.with_name(root.name + ".shards")
    shards_root.mkdir(parents=True, exist_ok=True)
    for leftover in shards_root.glob(".tmp-*"):  # songs that were in flight when a run was killed
        shutil.rmtree(leftover, ignore_errors=True)
    shard = {s: shards_root / request.shard_name(s) for s in songs}
    marks: dict[str, dict] = {}
    for s in songs:
        if (shard[s] / _SHARD_MARK).exists():
            marks[s] = json.loads((shard[s] / _SHARD_MARK).read_text())
            result.reused.append(s)
    tasks = {s: (s, rollouts, expert, seed, str(shard[s]), str(midi_dir) if midi_dir else None, dart_noise,
                 transpose, learner, beta, dagger_round, learner_sha256, numerics_mode)
             for s in songs if s not in marks}
    with progress_bar(progress and bool(tasks), f"collect {len(tasks)} songs × {rollouts}", len(tasks)) as advance:
        for song, out in fan_out(_collect_song_safely, tasks, workers, ray_address,
                                 env=numerics.worker_env(numerics_mode, remote=bool(ray_address)) if tasks else None):
            if isinstance(out, Exception):
                out = {"error": f"{song}: {out}"}
            if "error" in out:
                result.errors[song] = out["error"]
            else:
                marks[song] = out
                result.collected.append(song)
            advance()
    done = [s for s in songs if s in marks]
    if done:
        merge_started = time.perf_counter()
        _merge([shard[s] for s in done], root, repo_id, request, [marks[s] for s in done], result.errors)
        result.merge_seconds = time.perf_counter() - merge_started
    result.episodes = sum(len(marks[s]["episodes"]) for s in done)
    result.frames = sum(marks[s]["frames"] for s in done)
    result.seconds = time.perf_counter() - started
    return result
