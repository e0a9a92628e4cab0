"""`rp1m-bench dagger`: DAgger with the training-free expert, which can label any state.

Round 0 trains the policy on the offline dataset. Each round r >= 1 rolls the current policy out on
the training songs with a β-mixture (`actors.MixtureActor`: the expert's action executed on a
share β_r = beta · beta_decay^(r-1) of the steps, the policy's otherwise); the expert labels every
visited state, and is told what was executed, so that its tracker follows the real state. The
labelled episodes (metadata: round, β, the policy checkpoint's sha256) are collected into
`out/round-<r>/rp1m`, merged with the offline data and the earlier rounds into `out/data/rp1m`,
and training continues on the aggregate (the same run folder, `steps_per_round` more steps).
Every round is scored on both splits; `out/dagger.json` and `out/dagger.png` hold the curve.

Resumable per round: a finished round is not redone; a killed one redoes at most its own work
(collection and training resume where they were).
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path

from rp1m_bench.atomic import write_json
from rp1m_bench.dataset import collect, dataset_root, episodes_table
from rp1m_bench.dataset.collect import merge_datasets
from rp1m_bench.errors import Rp1mError
from rp1m_bench.evaluation import score_splits
from rp1m_bench.evaluation.submission import checkpoint_sha256
from rp1m_bench.music.splits import split_songs
from rp1m_bench.render.figures import plot_dagger
from rp1m_bench.train.loop import TrainSettings, train

STATE_FILE = "dagger.json"


@dataclass
class DaggerSettings:
    policy: str
    songs: int = 12  # a nested subset size of the training pool
    rounds: int = 4  # DAgger rounds after round 0 (offline training)
    root: Path | None = None  # the offline dataset (default $HF_LEROBOT_HOME/rp1m)
    out: Path = Path("runs/dagger")
    beta: float = 0.5  # round 1's share of steps on which the expert's action is executed
    beta_decay: float = 0.5  # β_r = beta · beta_decay^(r - 1)
    rollouts: int = 1  # labelled episodes per training song per round
    expert: str = "expert"
    steps: int = 1000  # training steps of round 0
    steps_per_round: int = 1000
    seed: int = 0
    batch_size: int | None = None
    overrides: dict = field(default_factory=dict)
    workers: int | None = None
    score: bool = True  # score each round on both splits
    progress: bool = True

    def beta_of(self, r: int) -> float:
        return 1.0 if r == 0 else self.beta * self.beta_decay ** (r - 1)


def dagger_title(settings: dict) -> str:
    """Returns the rounds plot's title from a run's settings (`DaggerSettings` fields, as in dagger.json)."""
    return (f"DAgger with the training-free expert\n{settings['policy']}, {settings['songs']} songs, "
            f"+{settings['steps_per_round']:,} steps per round")


def _train(settings: DaggerSettings, root: Path, steps: int):
    return train(TrainSettings(
        policy=settings.policy, songs=settings.songs, steps=steps, seed=settings.seed, root=root,
        out=settings.out / "policy", overrides=settings.overrides, batch_size=settings.batch_size, eval_songs=0,
        wandb_mode="disabled", progress=settings.progress))


def _record(settings: DaggerSettings, r: int, root: Path, run) -> dict:
    table = episodes_table(root)
    row = {"round": r, "beta": settings.beta_of(r), "step": run.step, "episodes": len(table),
           "frames": int(table["length"].sum()), "labelled_episodes": int((table["dagger_round"] > 0).sum())
           if "dagger_round" in table else 0}
    if settings.score:
        scores = score_splits(run.out / "checkpoint", None, settings.seed, settings.workers)
        row.update(id_f1=scores["in_distribution"]["f1"], ood_f1=scores["out_of_distribution"]["f1"],
                   id_onset_f1=scores["in_distribution"]["onset_f1"],
                   ood_onset_f1=scores["out_of_distribution"]["onset_f1"])
    return row


def _collect_round(settings: DaggerSettings, r: int, sources: list[Path]) -> Path:
    """Collects round r's labelled episodes and merges them after `sources`; returns the aggregate."""
    checkpoint = settings.out / "policy" / "checkpoint"
    learner_hash = checkpoint_sha256(checkpoint)
    round_root = settings.out / f"round-{r}" / "rp1m"
    result = collect(split_songs("train", settings.songs), settings.rollouts, settings.expert, root=round_root,
                     seed=settings.seed + r, workers=settings.workers, progress=settings.progress,
                     learner=f"policy:{checkpoint}", beta=settings.beta_of(r), dagger_round=r,
                     learner_sha256=learner_hash)
    if result.errors:
        raise Rp1mError(f"DAgger round {r}: labelling failed on {next(iter(result.errors))}: "
                        f"{next(iter(result.errors.values()))}")
    aggregate = settings.out / "data" / "rp1m"
    merge_datasets([*sources, round_root], aggregate,
                   files={"rp1m_dagger.json": {"rounds": r, "sources": [str(s) for s in [*sources, round_root]]}})
    return aggregate


def run_dagger(settings: DaggerSettings) -> dict:
    """Runs (or completes) the DAgger rounds; returns the per-round report (also out/dagger.json)."""
    if settings.rounds < 0 or not 0 <= settings.beta <= 1 or not 0 <= settings.beta_decay <= 1:
        raise Rp1mError("--rounds must be >= 0, --beta and --beta-decay in [0, 1]")
    out = Path(settings.out)
    out.mkdir(parents=True, exist_ok=True)
    state_path = out / STATE_FILE
    state = json.loads(state_path.read_text()) if state_path.exists() else {"rounds": []}
    config = {k: str(v) if isinstance(v, Path) else v for k, v in asdict(settings).items()
              if k not in ("rounds", "workers", "progress", "score")}
    if state.get("settings", config) != config:
        raise Rp1mError(f"{out} holds a DAgger run with other settings; use another --out")
    state["settings"] = config
    offline = dataset_root(settings.root)
    sources = [offline] + [out / f"round-{row['round']}" / "rp1m" for row in state["rounds"] if row["round"] > 0]
    for r in range(len(state["rounds"]), settings.rounds + 1):
        if r == 0:
            root = offline
        else:
            root = _collect_round(settings, r, sources)
            sources.append(out / f"round-{r}" / "rp1m")
        run = _train(settings, root, settings.steps + r * settings.steps_per_round)
        state["rounds"].append(_record(settings, r, root, run))
        write_json(state_path, state)
        if settings.score:
            plot_dagger(state["rounds"], out / "dagger.png", title=dagger_title(config))
    return state
