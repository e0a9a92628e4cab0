"""`rp1m-bench benchmark`: the paper's multi-task table — policies × nested song counts × seeds.

Each cell trains a policy on the first N pool songs (`rp1m-bench train`, resumable), scores the
checkpoint with the shared evaluator on the in-distribution and out-of-distribution songs, and
writes the cell's JSON (a leaderboard submission: per-song P/R/F1 on both splits) under
`<results>/cells/`. Finished cells are not redone; an interrupted cell resumes its training. A cell
scored under another MuJoCo release is scored again from its checkpoint (trained again where the
checkpoint is gone), so one table never mixes physics releases. The none/random floors are scored
the same way. The table is the mean over seeds.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from policies import REGISTRY, make_config
from policies.checkpoint import checkpoint_folder
from rp1m_bench.actors import FLOORS
from rp1m_bench.atomic import write_json, write_text
from rp1m_bench.config import locked, read_yaml
from rp1m_bench.dataset import (
    DatasetMissing,
    collect,
    collection_info,
    content_sha256,
    data_sha256,
    dataset_root,
    episodes_table,
)
from rp1m_bench.errors import Rp1mError
from rp1m_bench.evaluation import SPLITS, check_inference, score_actor, score_splits
from rp1m_bench.evaluation.paper import paper_f1
from rp1m_bench.evaluation.submission import (
    EVAL_SEED,
    checkpoint_sha256,
    code_version,
    file_sha256,
    make_submission,
    scored_under,
    verification_record,
)
from rp1m_bench.music.splits import split_songs, subsets
from rp1m_bench.render.figures import plot_f1_vs_songs
from rp1m_bench.train import TrainSettings, train

SPLIT_KEYS = {split: key for key, split in SPLITS.items()}  # "id" -> "in_distribution", ...


def _positive(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool) and v > 0


@dataclass
class Budget:
    """One policy's training budget in a budgets file; None: the benchmark run's own setting."""

    steps: int | None = None
    batch_size: int | None = None
    seeds: list[int] | None = None
    overrides: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        checks = {"steps": self.steps is None or _positive(self.steps),
                  "batch_size": self.batch_size is None or _positive(self.batch_size),
                  "seeds": self.seeds is None or (isinstance(self.seeds, list) and bool(self.seeds)
                                                  and all(isinstance(x, int) for x in self.seeds)),
                  "overrides": isinstance(self.overrides, dict)}
        for key, ok in checks.items():
            if not ok:
                raise ValueError(f"bad {key} {getattr(self, key)!r} (steps and batch_size: positive integers, "
                                 "seeds: a list of integers, overrides: a mapping)")


def load_budgets(path: Path) -> dict[str, Budget]:
    """Reads per-policy training budgets (YAML: policy -> steps, batch_size, seeds, overrides); the
    overrides are checked against the policy's config here, before any cell trains."""
    data = read_yaml(path) or {}
    if not isinstance(data, dict):
        raise Rp1mError(f"{path}: expected a mapping of policy name -> budget, got {type(data).__name__}")
    budgets = {}
    for policy, budget in data.items():
        if policy not in REGISTRY:
            raise Rp1mError(f"{path}: unknown policy {policy!r}; known: {sorted(REGISTRY)}")
        try:
            budgets[policy] = locked(Budget, budget or {}, "budget", coerce=False)
            make_config(policy, budgets[policy].overrides)
        except ValueError as exc:
            raise Rp1mError(f"{path}: {policy}: {exc}") from None
    return budgets


@dataclass
class GridSettings:
    policies: list[str]
    songs: list[int]
    steps: int = 2000
    seeds: list[int] = field(default_factory=lambda: [0])
    root: Path | None = None
    runs: Path = Path("runs/benchmark")
    results: Path = Path("benchmarks/results/grid")
    batch_size: int | None = None
    diffusion_inference: str | None = "ddim-10"  # the fast mode; "ddpm" is the paper's (slow on a CPU)
    workers: int | None = None
    progress: bool = True
    overrides: dict = field(default_factory=dict)  # config overrides for every policy of this run
    collect: bool = True  # collect the songs the dataset lacks first (the default expert), so one command suffices
    rollouts: int = 2
    budgets: dict[str, Budget] = field(default_factory=dict)  # per policy, over the values above (`load_budgets`)

    def __post_init__(self) -> None:
        check_inference(self.diffusion_inference)  # before hours of training, not at scoring

    def budget(self, policy: str) -> Budget:
        """The steps, batch size, seeds and config overrides one policy trains with."""
        mine = self.budgets.get(policy, Budget())
        return Budget(mine.steps or self.steps, mine.batch_size or self.batch_size,
                      list(mine.seeds or self.seeds), {**self.overrides, **mine.overrides})

    def inference(self, policy: str) -> str | None:
        return self.diffusion_inference if policy.startswith("dp") else None


def _checkout(results: Path) -> Path | None:
    """The git checkout holding a results folder (the nearest folder above it with a `.git`), or None."""
    here = Path(os.path.abspath(results))  # not resolve(): a symlinked runs/ inside the checkout stays inside
    return next((f for f in (here, *here.parents) if (f / ".git").exists()), None)


def _recorded(path: Path, results: Path) -> str:
    """A path as a results folder records it: relative to the checkout holding the folder, so that
    committed results name no machine's folders and resolve from any working directory; absolute
    outside a checkout or when the path lies outside it."""
    base, path = _checkout(results), Path(os.path.abspath(path))
    return path.relative_to(base).as_posix() if base and path.is_relative_to(base) else str(path)


def _resolved(recorded: str, results: Path) -> Path:
    """The path `_recorded` wrote for a results folder."""
    path, base = Path(recorded), _checkout(results)
    return base / path if base and not path.is_absolute() else path


def _floor_cell(actor: str, seed: int, workers: int | None, progress: bool = False) -> dict:
    return {"policy": actor, "seed": seed, "code_version": code_version(),
            "results": score_actor(actor, seed, workers, progress)}


def recipe(dataset: dict) -> str:
    """Returns how the dataset was collected, for method names: "4 rollouts/song, DART 0.05"."""
    parts = [f"{dataset['rollouts']} rollout{'s' if dataset['rollouts'] != 1 else ''}/song"] if dataset.get("rollouts") else []
    if dataset.get("dart_noise"):
        parts.append(f"DART {dataset['dart_noise']:g}")
    if dataset.get("transpose"):
        parts.append(f"transposed ±{dataset['transpose']}")
    return ", ".join(parts)


def method_name(policy: str, songs: int, seed: int, dataset: dict | None = None) -> str:
    """Returns a cell's leaderboard method name, e.g. "bc-mlp (12 songs, seed 0; 4 rollouts/song, DART 0.05)"."""
    how = recipe(dataset or {})
    return f"{policy} ({songs} songs, seed {seed}{'; ' + how if how else ''})"


def _rescore(cell: dict, path: Path, settings: GridSettings) -> dict | None:
    """Scores a finished cell again under this MuJoCo release from its checkpoint (the training does
    not depend on the physics) and writes it; None when the checkpoint is gone or is not the one the
    cell scored (trained again since)."""
    try:
        folder = checkpoint_folder(_resolved(cell["checkpoint"], settings.results))
        if checkpoint_sha256(folder) != cell["submission"]["checkpoint_sha256"]:
            return None
    except (Rp1mError, OSError):
        return None
    inference = cell.get("grid", {}).get("inference")
    results = score_splits(folder, inference, EVAL_SEED, settings.workers, progress=settings.progress)
    cell = {**cell, "eval_seed": EVAL_SEED, "submission": make_submission(
        folder, method=cell["submission"]["method"], inference=inference, results=results)}
    write_json(path, cell)
    return cell


def _release(cell: dict) -> str | None:
    """The MuJoCo release that scored a grid cell (its submission) or a floor (the cell itself)."""
    return scored_under(cell.get("submission", cell))


def _current(cell: dict) -> bool:
    return _release(cell) == mujoco.__version__


def _read_cell(path: Path) -> dict | None:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


def run_cell(settings: GridSettings, policy: str, songs: int, seed: int, dataset: dict | None = None) -> dict:
    """Trains and scores one cell, or returns it when it is already done (a finished cell whose
    method name lacks the dataset's recipe gets the name, its scores untouched; one scored under
    another MuJoCo release is scored again from its checkpoint, or trained again without it)."""
    path = settings.results / "cells" / f"{policy}-{songs}-s{seed}.json"
    budget = settings.budget(policy)
    want = {"steps": budget.steps, "batch_size": budget.batch_size, "inference": settings.inference(policy),
            **({"overrides": budget.overrides} if budget.overrides else {})}
    method = method_name(policy, songs, seed, dataset)
    inference = want["inference"]
    cell = _read_cell(path) if path.exists() else None
    if cell is not None and cell.get("grid") == want:
        if cell["submission"]["method"] != method:
            cell["submission"]["method"] = method
            write_json(path, cell)
        if _current(cell):
            return cell
        rescored = _rescore(cell, path, settings)
        if rescored is not None:
            return rescored
    run = train(TrainSettings(policy=policy, songs=songs, steps=budget.steps, seed=seed, root=settings.root,
                              out=settings.runs / f"{policy}-{songs}-s{seed}", batch_size=budget.batch_size,
                              overrides=budget.overrides, eval_songs=0, wandb_mode="disabled",
                              progress=settings.progress))
    results = score_splits(run.out / "checkpoint", inference, EVAL_SEED, settings.workers, progress=settings.progress)
    submission = make_submission(run.out, method=method, inference=inference, results=results)
    cell = {"policy": policy, "songs": songs, "seed": seed, "eval_seed": EVAL_SEED, "grid": want,
            "checkpoint": _recorded(run.out / "checkpoint", settings.results),
            "train_samples_per_second": round(run.samples_per_second, 1), "submission": submission}
    write_json(path, cell)
    return cell


def _results(cell: dict) -> dict:
    """A cell's scores: its submission's (policy cells) or its own (the floors)."""
    return cell["submission"]["results"] if "submission" in cell else cell["results"]


def table_rows(cells: list[dict], floors: list[dict]) -> list[dict]:
    """Returns the table's rows: mean F1 and onset F1 over seeds per (policy, songs, split)."""
    rows = []
    groups: dict[tuple, list[dict]] = {}
    for cell in cells:
        groups.setdefault((cell["policy"], cell["songs"]), []).append(cell)
    for floor in floors:
        groups.setdefault((floor["policy"], 0), []).append(floor)
    for (policy, songs), members in sorted(groups.items()):
        for split, key in SPLIT_KEYS.items():
            scores = [_results(m)[key] for m in members]
            f1 = [r["f1"] for r in scores]
            onset = [r.get("onset_f1", float("nan")) for r in scores]
            budget = members[0].get("grid", {})
            rows.append({"policy": policy, "songs": songs or None, "split": split, "f1": float(np.mean(f1)),
                         "f1_std": float(np.std(f1)), "onset_f1": float(np.mean(onset)), "seeds": len(members),
                         "steps": budget.get("steps"), "batch_size": budget.get("batch_size"),
                         "inference": budget.get("inference"), "overrides": budget.get("overrides"),
                         "paper_f1": paper_f1(policy, songs, split) if songs else None})
    return rows


def markdown(rows: list[dict], settings: GridSettings, dataset: dict, cells: list[dict] = ()) -> str:
    songs = sorted({r["songs"] for r in rows if r["songs"]})
    lines = [
        "# Multi-task benchmark (the paper's Table 2 layout)", "",
        f"Dataset: {dataset.get('episodes')} episodes, {dataset.get('frames')} frames, {dataset.get('songs')} songs "
        f"(expert `{dataset.get('expert')}`"
        + "".join(text.format(dataset[key]) for key, text in (
            ("rollouts", ", {} rollouts per song"), ("dart_noise", ", DART noise {}"), ("transpose", ", transposed within ±{}"))
            if dataset.get(key))
        + f", episode F1 mean {dataset.get('f1_mean', float('nan')):.3f}). "
        f"Scored under MuJoCo {', '.join(sorted({str(_release(c)) for c in cells})) or '-'}"
        + (f" (collected under {dataset['mujoco']}). " if dataset.get("mujoco") else
           " (collected under a MuJoCo release it did not record). ")
        + "Cells: per-step key-press F1 / note-onset F1, mean over seeds; paper values in brackets.", "",
        "Training budgets:", "",
    ]
    if dataset.get("left_out"):
        lines[-2:-2] = [f"Left out: {', '.join(dataset['left_out'])} (scored under another MuJoCo release, their "
                        "checkpoints gone; delete them, or run the grid with their budgets to train them again).", ""]
    budgets = {}  # policy -> (budget text, seed count) -> song counts
    for r in rows:
        if r["songs"]:
            text = (f"{r['steps']} steps, batch {r['batch_size'] or 'per config'}"
                    + (f", acting with {r['inference']}" if r["inference"] else "")
                    + (f", overrides {r['overrides']}" if r.get("overrides") else ""))
            budgets.setdefault(r["policy"], {}).setdefault((text, r["seeds"]), set()).add(r["songs"])
    for policy, groups in budgets.items():
        parts = [f"{text}, {n} seed(s)" + (f" at {', '.join(map(str, sorted(at)))} songs" if len(groups) > 1 else "")
                 for (text, n), at in sorted(groups.items(), key=lambda g: min(g[1]))]
        lines.append(f"- {policy}: {'; '.join(parts)}")
    lines.append("")
    for split, title in (("id", "In-distribution"), ("ood", "Out-of-distribution")):
        lines += [f"## {title}", "", "| policy | " + " | ".join(f"{n} songs" for n in songs) + " |",
                  "|---|" + "---:|" * len(songs)]
        for policy in dict.fromkeys(r["policy"] for r in rows):
            cells = []
            for n in songs:
                match = [r for r in rows if r["policy"] == policy and r["split"] == split and r["songs"] in (n, None)]
                if not match:
                    cells.append("—")
                    continue
                r = match[0]
                paper = f" [{r['paper_f1']:.3f}]" if r["paper_f1"] is not None and r["songs"] == n else ""
                cells.append(f"{r['f1']:.3f} / {r['onset_f1']:.3f}{paper}")
            lines.append(f"| {policy} | " + " | ".join(cells) + " |")
        lines.append("")
    return "\n".join(lines)


def plot(rows: list[dict], path: Path) -> Path:
    """Draws the table as F1 against the number of training songs, with the floors as levels."""
    series, floors = {}, {}
    for r in rows:
        if r["songs"]:
            series.setdefault((r["policy"], r["split"]), []).append((r["songs"], r["f1"]))
        else:
            floors[(r["policy"], r["split"])] = r["f1"]
    return plot_f1_vs_songs(series, path, floors)


def write_leaderboard_entries(results: Path, cells: list[dict], floors: list[dict]) -> None:
    """Writes each cell's leaderboard submission (`submissions/`), its verification record — the
    scores this grid run measured when it scored the checkpoint (`verified/`) — and the floors at
    the evaluation seed (`floors.json`), for `leaderboard render`, or for `leaderboard import` onto the board."""
    for cell in cells:
        name = f"{cell['policy']}-{cell['songs']}-s{cell['seed']}.json"
        path = results / "submissions" / name
        write_json(path, cell["submission"])
        record = verification_record(cell["submission"], file_sha256(path), cell["submission"]["results"],
                                     by=f"rp1m-bench benchmark ({_recorded(results, results)})",
                                     eval_seed=cell.get("eval_seed", cell["seed"]))  # older cells: scored at their seed
        record["verified"] = cell["submission"].get("created", record["verified"])
        record["code_version"] = cell["submission"]["code_version"]
        write_json(results / "verified" / name, record)
    at_seed = [f for f in floors if f["seed"] == EVAL_SEED]
    if at_seed:
        actors = {f["policy"]: {"id": f["results"]["in_distribution"]["f1"], "ood": f["results"]["out_of_distribution"]["f1"]}
                  for f in at_seed}
        write_json(results / "floors.json", {"source": _recorded(results / "cells", results), "eval_seed": EVAL_SEED, "actors": actors,
                                         "mujoco": sorted({str(_release(f)) for f in at_seed})})


def _check_one_dataset(results: Path, dataset: dict, root: Path | None) -> None:
    """Raises when a finished cell in the results folder was trained on another dataset than the
    one at `root`: the table describes one dataset, and a finished cell is reused, not retrained.
    A cell is compared by its data's hash (`data_sha256`: the values) where it recorded one, else by
    its files' (`content_sha256`, which another pyarrow changes); one with neither is not checked."""
    for path in sorted((results / "cells").glob("*.json")):
        cell = json.loads(path.read_text())
        recorded = cell.get("submission", {}).get("dataset", {})
        kind = "data_sha256" if recorded.get("data_sha256") else "content_sha256"
        theirs, ours = recorded.get(kind), dataset.get(kind)
        if theirs and ours and theirs != ours:
            raise Rp1mError(f"{path} was trained on dataset {kind} {theirs[:12]}, but {dataset_root(root)} holds "
                            f"{ours[:12]}: a table describes one dataset; use another --results folder")


def run_grid(settings: GridSettings) -> dict:
    """Runs (or completes) the grid and writes table.md, table.json and f1_vs_songs.png; returns the table."""
    bad = [n for n in settings.songs if n not in subsets()]
    if bad:
        raise Rp1mError(f"--songs must be nested subset sizes {list(subsets())}, got {bad}")
    if settings.collect:
        wanted = split_songs("train", max(settings.songs))
        try:
            have = set(episodes_table(dataset_root(settings.root))["song_id"])
        except DatasetMissing:
            have = set()
        if not set(wanted) <= have:
            result = collect(wanted, settings.rollouts, root=settings.root, workers=settings.workers,
                             progress=settings.progress)
            if result.errors:
                raise Rp1mError(f"collection failed for {len(result.errors)} songs: {next(iter(result.errors.values()))}")
    table = episodes_table(settings.root)
    request = collection_info(settings.root).get("request", {})
    dataset = {"episodes": len(table), "frames": int(table["length"].sum()), "songs": int(table["song_id"].nunique()),
               "f1_mean": float(table["f1"].mean()), "expert": request.get("expert"),
               **{k: request[k] for k in ("rollouts", "dart_noise", "transpose") if k in request}}
    dataset["mujoco"] = collection_info(settings.root).get("settings", {}).get("mujoco")
    dataset["content_sha256"] = content_sha256(settings.root)
    dataset["data_sha256"] = data_sha256(settings.root)
    _check_one_dataset(settings.results, dataset, settings.root)
    seeds = sorted({s for p in settings.policies for s in settings.budget(p).seeds})
    for actor in FLOORS:
        for seed in seeds:
            path = settings.results / "cells" / f"{actor}-s{seed}.json"
            if not path.exists():  # one of another release is scored again with the table's cells below
                write_json(path, _floor_cell(actor, seed, settings.workers, settings.progress))
    for p in settings.policies:
        for n in settings.songs:
            for s in settings.budget(p).seeds:
                run_cell(settings, p, n, s, dataset)
    # the table shows every finished cell in the folder, also those of earlier runs with other budgets,
    # and the floors of every seed scored so far, whichever seeds this invocation asked for; a cell of
    # another MuJoCo release is scored again (floors too), or left out and named when its checkpoint is gone
    cells, floors, left_out = [], [], []
    for path in sorted((settings.results / "cells").glob("*.json")):
        cell = _read_cell(path)
        if cell is None:
            raise Rp1mError(f"{path}: not a readable grid cell (JSON); delete it to run that cell again")
        if cell["policy"] in FLOORS:
            if not _current(cell):
                cell = _floor_cell(cell["policy"], cell["seed"], settings.workers, settings.progress)
                write_json(path, cell)
            floors.append(cell)
        elif "grid" in cell:
            if not _current(cell):
                cell = _rescore(cell, path, settings)
            if cell is None:
                left_out.append(path.name)
            else:
                cells.append(cell)
    dataset["left_out"] = left_out
    rows = table_rows(cells, floors)
    settings.results.mkdir(parents=True, exist_ok=True)
    write_leaderboard_entries(settings.results, cells, floors)
    write_text(settings.results / "table.md", markdown(rows, settings, dataset, cells + floors))
    # each row carries its own budget (steps, batch size, seeds, inference, overrides)
    write_json(settings.results / "table.json", {"dataset": dataset, "rows": rows})
    plot(rows, settings.results / "f1_vs_songs.png")
    return {"rows": rows, "dataset": dataset}
