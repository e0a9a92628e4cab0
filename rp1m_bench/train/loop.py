"""`rp1m-bench train`: the one training loop every policy shares.

Layout of `out/`: `checkpoint/` (model.safetensors = the weights that act, EMA ones when the
policy keeps an EMA; policy.json = policy, config, normalizers, dataset and songs;
training_state.safetensors + training_state.json = raw weights, optimiser, EMA, RNG, step,
history), written atomically; `history.json`. Rerunning the same command resumes from it.

Several processes (GPUs, or CPU processes) train one model data-parallel through accelerate:
`accelerate launch --num_processes N -m rp1m_bench.cli train ...` (or torchrun). Every process
draws the same global batch and takes its share, so N processes follow the single-process run;
the first process alone writes checkpoints, logs and evaluates.
"""

from __future__ import annotations

import hashlib
import json
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import torch
from accelerate import Accelerator
from diffusers.optimization import get_scheduler
from diffusers.training_utils import EMAModel
from safetensors.torch import load_file

from policies import make_config, make_policy
from policies.base import make_ema
from policies.checkpoint import CheckpointError, read_meta, save_policy
from policies.normalizer import Normalizer
from rp1m_bench import precision
from rp1m_bench.atomic import recover, write_json
from rp1m_bench.checkpoint import load_optimizer, optimizer_tensors, state_tensors
from rp1m_bench.dataset import content_sha256, data_sha256, dataset_root, episodes_table, open_dataset
from rp1m_bench.dataset.frames import FrameStore, Horizons
from rp1m_bench.errors import Rp1mError
from rp1m_bench.evaluation import evaluate, mean_metrics
from rp1m_bench.music.splits import split_songs, subsets

TRAINING_STATE, TRAINING_STATE_JSON = "training_state.safetensors", "training_state.json"


@dataclass
class TrainSettings:
    policy: str
    songs: int = 12  # a nested subset size of the training pool
    steps: int = 1000
    seed: int = 0
    out: Path = Path("runs/policy")
    root: Path | None = None  # dataset folder (default $HF_LEROBOT_HOME/rp1m)
    repo_id: str = "rp1m"
    min_f1: float = 0.0  # keep episodes with F1 ≥ this
    overrides: dict = field(default_factory=dict)
    batch_size: int | None = None
    eval_every: int = 0  # 0: evaluate only at the end
    eval_songs: int = 3  # the first N in-distribution songs
    eval_workers: int | None = None
    save_every: int = 500
    log_every: int = 50
    wandb_mode: str = "offline"
    device: str = "auto"
    precision: str = "auto"  # bf16 autocast where matmuls are fast in it (AMX CPUs, CUDA), else fp32
    progress: bool = True

    def config_overrides(self) -> dict:
        return {**self.overrides, **({"batch_size": self.batch_size} if self.batch_size else {})}


@dataclass
class TrainResult:
    out: Path
    step: int
    history: list[dict]
    samples_per_second: float
    resumed_from: int = 0
    main: bool = True  # False on the other processes of a data-parallel run


class _Loss(torch.nn.Module):
    """The policy's training loss as a forward pass, so that DistributedDataParallel (which syncs
    gradients from hooks around forward) sees it."""

    def __init__(self, policy) -> None:
        super().__init__()
        self.policy = policy

    def forward(self, obs, actions):
        return self.policy.compute_loss(obs, actions)


def pick_device(device: str) -> str:
    if device == "auto":
        return "cuda" if torch.cuda.is_available() else "cpu"
    return device


def training_episodes(settings: TrainSettings) -> tuple[list[str], list[int], str]:
    """Returns (training songs, episode indices, dataset id) for the settings, or raises saying why not."""
    if settings.songs not in subsets():
        raise Rp1mError(f"--songs must be one of the nested subset sizes {list(subsets())}, got {settings.songs}")
    songs = split_songs("train", settings.songs)
    root = dataset_root(settings.root, settings.repo_id)
    table = episodes_table(root, settings.repo_id)
    if "song_id" not in table or "f1" not in table:
        raise Rp1mError(f"{root}: episodes have no rp1m/song_id and rp1m/f1 columns; not an RP1M dataset")
    missing = [s for s in songs if s not in set(table["song_id"])]
    if missing:
        raise Rp1mError(
            f"{root} lacks {len(missing)} of the first {settings.songs} training songs (e.g. {missing[0]}); "
            f"collect them with `rp1m-bench collect --songs {settings.songs}`"
        )
    keep = table["song_id"].isin(songs) & (table["f1"] >= settings.min_f1)
    episodes = [int(e) for e in table.loc[keep, "episode_index"]]
    if not episodes:
        raise Rp1mError(f"no episode of the first {settings.songs} songs has F1 ≥ {settings.min_f1}")
    info = json.loads((root / "meta" / "info.json").read_text())
    digest = hashlib.sha256(json.dumps([info["total_episodes"], info["total_frames"], episodes]).encode()).hexdigest()
    return songs, episodes, f"{settings.repo_id}@{digest[:12]}"


def _wandb(settings: TrainSettings, out: Path, config: dict):
    if settings.wandb_mode == "disabled":
        return None
    try:
        import wandb
    except ImportError:
        return None
    return wandb.init(project="rp1m-bench", name=f"{settings.policy}-{settings.songs}-s{settings.seed}",
                      dir=str(out), mode=settings.wandb_mode, config=config, reinit=True)


@dataclass
class _Run:
    """What one training run holds while it trains (built by `_start`)."""

    settings: TrainSettings
    config: object
    policy: torch.nn.Module
    optimizer: torch.optim.Optimizer
    scheduler: object
    ema: EMAModel | None
    generator: torch.Generator
    store: FrameStore
    accelerator: Accelerator
    device: str
    mixed: str
    out: Path
    meta: dict  # policy.json's fields beyond the policy's own (dataset, songs, seed, ...)
    fit_info: dict
    step: int = 0
    history: list = field(default_factory=list)

    @property
    def checkpoint(self) -> Path:
        return self.out / "checkpoint"

    @property
    def main(self) -> bool:
        return self.accelerator.is_main_process


def _check_resumable(settings: TrainSettings, ckpt: Path, config, songs: list[str]) -> dict:
    """Returns the metadata of the checkpoint to resume, or raises when it is another run's."""
    meta = read_meta(ckpt)
    if meta["policy"] != settings.policy:
        raise CheckpointError(f"{settings.out} holds a {meta['policy']!r} run, not {settings.policy!r}; use another --out")
    # the saved config read back (a field added since it was saved takes its default) against this run's
    try:
        saved = json.loads(json.dumps(type(config).from_dict(meta["config"]).to_json()))
    except (TypeError, ValueError):  # keys or values this code does not know
        saved = None
    same_config = saved == json.loads(json.dumps(config.to_json()))
    if not same_config or meta["training_songs"] != songs or meta["seed"] != settings.seed:
        raise CheckpointError(f"{settings.out} holds a run with other settings (config, songs or seed); use another --out")
    return meta


def _start(settings: TrainSettings) -> _Run:
    """Returns a run built from the settings, or restored from its checkpoint when one exists."""
    device = pick_device(settings.device)
    accelerator = Accelerator(cpu=device == "cpu")
    rank, world = accelerator.process_index, accelerator.num_processes
    if device != "cpu":
        device = str(accelerator.device)
    try:
        mixed = precision.resolve(settings.precision, device)
    except ValueError as exc:
        raise Rp1mError(f"--precision: {exc}") from None
    config = make_config(settings.policy, settings.config_overrides())
    if config.batch_size % world:
        raise Rp1mError(f"batch size {config.batch_size} does not split evenly over {world} processes")
    songs, episodes, dataset_id = training_episodes(settings)
    out = Path(settings.out)
    ckpt = out / "checkpoint"
    recover(ckpt)  # a kill between the two renames of a save leaves the previous checkpoint whole
    resume = (ckpt / TRAINING_STATE_JSON).exists()
    saved = _check_resumable(settings, ckpt, config, songs) if resume else None
    torch.manual_seed(settings.seed + rank)  # per-process noise (diffusion, dropout)
    np.random.seed((settings.seed + rank) % 2**32)
    generator = torch.Generator().manual_seed(settings.seed)  # the same batches on every process
    dataset = open_dataset(settings.root, settings.repo_id)
    store = FrameStore(dataset, Horizons(config.n_obs_steps, config.horizon), episodes, device=device)
    if saved:
        obs_norm = Normalizer.from_json(saved["obs_normalizer"])
        act_norm = Normalizer.from_json(saved["action_normalizer"])
    else:
        obs_all = torch.cat([store.data["observation.state"], store.data["observation.environment_state"]], -1)
        obs_norm, act_norm = Normalizer.fit(obs_all.cpu()), Normalizer.fit(store.data["action"].cpu())
    policy = make_policy(settings.policy, config, obs_norm, act_norm).to(device)
    fit_info = {} if saved else policy.fit_data(act_norm(store.data["action"].cpu()), generator)
    opt_class = torch.optim.AdamW if config.optimizer == "adamw" else torch.optim.Adam
    optimizer = opt_class(policy.parameter_groups(), lr=config.lr, betas=config.betas)
    scheduler = get_scheduler(config.lr_scheduler, optimizer, num_warmup_steps=config.lr_warmup_steps,
                              num_training_steps=settings.steps)
    ema = make_ema(policy.parameters(), config.ema_power) if config.ema_power > 0 else None
    meta = {"dataset": dataset_id, "dataset_root": str(dataset.root), "dataset_sha256": content_sha256(dataset.root),
            "dataset_data_sha256": data_sha256(dataset.root),
            "training_songs": songs,
            "episodes": len(episodes), "frames": len(store), "min_f1": settings.min_f1, "seed": settings.seed}
    run = _Run(settings, config, policy, optimizer, scheduler, ema, generator, store, accelerator, device, mixed,
               out, meta, fit_info)
    if saved:
        _restore(run)
    return run


def _restore(run: _Run) -> None:
    """Loads the raw weights, optimiser, schedule, EMA, RNGs, step and history of the checkpoint."""
    tensors = load_file(str(run.checkpoint / TRAINING_STATE))
    state = json.loads((run.checkpoint / TRAINING_STATE_JSON).read_text())
    run.policy.load_state_dict({k[6:]: v for k, v in tensors.items() if k.startswith("model.")})
    load_optimizer(run.optimizer, tensors, "optim", state["optimizer"]["param_groups"])
    run.scheduler.load_state_dict(state["scheduler"])
    if run.ema is not None:
        run.ema.load_state_dict({**state["ema"], "shadow_params": [tensors[f"ema.{i}"] for i in range(state["ema_count"])]})
    torch.set_rng_state(tensors["rng.torch"])
    run.generator.set_state(tensors["rng.generator"])
    run.step, run.history = state["step"], state["history"]
    run.fit_info = state.get("fit_info", {})


def _save(run: _Run) -> None:
    """Writes the checkpoint (`save_policy`: the acting weights, EMA ones when there is an EMA,
    and the training state beside them) and history.json."""
    policy, ema = run.policy, run.ema
    acting = state_tensors(policy)
    if ema is not None:  # the EMA weights act; the raw ones keep training
        shadow = dict(zip([n for n, _ in policy.named_parameters()], ema.shadow_params))
        acting.update({n: p.detach().contiguous().clone() for n, p in shadow.items()})
    tensors = {f"model.{k}": v for k, v in state_tensors(policy).items()}
    opt_tensors, param_groups = optimizer_tensors(run.optimizer, "optim")
    tensors.update(opt_tensors)
    ema_meta = {}
    if ema is not None:
        ema_state = ema.state_dict()
        for i, p in enumerate(ema_state.pop("shadow_params")):
            tensors[f"ema.{i}"] = p.detach().contiguous().clone()
        ema_meta = ema_state
    tensors["rng.torch"] = torch.get_rng_state()
    tensors["rng.generator"] = run.generator.get_state()
    settings = run.settings
    state = {"step": run.step, "history": run.history, "optimizer": {"param_groups": param_groups},
             "scheduler": run.scheduler.state_dict(), "ema": ema_meta,
             "ema_count": len(ema.shadow_params) if ema is not None else 0, "fit_info": run.fit_info,
             "settings": {**asdict(settings), "out": str(run.out), "root": str(settings.root)}}
    save_policy(run.checkpoint, policy, weights={k: v.cpu() for k, v in acting.items()},
                files={TRAINING_STATE: {k: v.detach().cpu().contiguous() for k, v in tensors.items()},
                       TRAINING_STATE_JSON: state},
                step=run.step, **run.meta)
    write_json(run.out / "history.json", run.history)


def _evaluate(run: _Run) -> dict:
    """Saves, then scores the checkpoint on the first `eval_songs` in-distribution songs."""
    _save(run)
    settings = run.settings
    ids = split_songs("id")[: settings.eval_songs]
    results = evaluate(f"policy:{run.checkpoint}", ids, seed=settings.seed, workers=settings.eval_workers,
                       progress=False)
    scores = mean_metrics(results)
    return {"step": run.step, "eval_f1": scores.get("f1"), "eval_onset_f1": scores.get("onset_f1"),
            "eval_songs": len(ids), "eval_errors": [r.error for r in results if r.error]}


def _update(run: _Run, loss_fn) -> dict[str, float]:
    """Takes one optimiser step on this process's share of a global batch; returns its logs."""
    config, world, rank = run.config, run.accelerator.num_processes, run.accelerator.process_index
    index = torch.randint(0, len(run.store), (config.batch_size,), generator=run.generator)[rank::world].to(run.device)
    obs, actions = run.policy.training_batch(run.store.batch(index))
    with precision.autocast(run.mixed, run.device):
        loss, logs = loss_fn(obs, actions)
    run.optimizer.zero_grad(set_to_none=True)
    loss.backward()
    if config.grad_clip_norm > 0:
        torch.nn.utils.clip_grad_norm_(run.policy.parameters(), config.grad_clip_norm)
    run.optimizer.step()
    run.scheduler.step()
    if run.ema is not None:
        run.ema.step(run.policy.parameters())
    run.step += 1
    return {"loss": float(loss.detach()), **logs}


def _log_entry(run: _Run, running: dict[str, float], n: int) -> dict:
    """Returns the history entry of the last n steps' summed logs (averaged over processes)."""
    if run.accelerator.num_processes > 1:
        values = run.accelerator.reduce(torch.tensor(list(running.values()), device=run.device), "mean")
        running = dict(zip(running, values.tolist()))
    return {"step": run.step, **{k: v / n for k, v in running.items()}, "lr": run.scheduler.get_last_lr()[0]}


def _progress(run: _Run):
    if not (run.settings.progress and run.main):
        return None
    from tqdm import tqdm

    settings = run.settings
    return tqdm(total=settings.steps, initial=run.step, desc=f"train {settings.policy} on {settings.songs} songs",
                unit="step", smoothing=0.05)


def train(settings: TrainSettings) -> TrainResult:
    """Trains (or resumes) a policy on the RP1M dataset; returns where it went and its history."""
    run = _start(settings)
    resumed_from = run.step
    run.out.mkdir(parents=True, exist_ok=True)
    wandb_run = _wandb(settings, run.out, {"policy": settings.policy, **run.config.to_json(), **run.meta}) if run.main else None
    world = run.accelerator.num_processes
    loss_fn = run.accelerator.prepare(_Loss(run.policy)) if world > 1 else _Loss(run.policy)
    bar = _progress(run)
    run.policy.train()
    started, first = time.perf_counter(), run.step
    running: dict[str, float] = {}
    while run.step < settings.steps:
        for k, v in _update(run, loss_fn).items():
            running[k] = running.get(k, 0.0) + v
        step = run.step
        if bar is not None:
            bar.update(1)
        if step % settings.log_every == 0 or step == settings.steps:
            entry = _log_entry(run, running, settings.log_every if step % settings.log_every == 0 else step % settings.log_every)
            running.clear()
            run.history.append(entry)
            if bar is not None:
                bar.set_postfix(loss=f"{entry['loss']:.4f}")
            if wandb_run is not None:
                wandb_run.log(entry, step=step)
        if settings.eval_every and step % settings.eval_every == 0 and step < settings.steps:
            if run.main:
                run.policy.eval()
                run.history.append(_evaluate(run))
                run.policy.train()
                if wandb_run is not None:
                    wandb_run.log(run.history[-1], step=step)
            run.accelerator.wait_for_everyone()
        elif step % settings.save_every == 0:
            if run.main:
                _save(run)
            run.accelerator.wait_for_everyone()
    rate = (run.step - first) * run.config.batch_size / max(time.perf_counter() - started, 1e-9)
    if bar is not None:
        bar.close()
    run.policy.eval()
    if run.main:
        last = run.history[-1] if run.history else {}
        if settings.eval_songs > 0 and not (last.get("step") == run.step and "eval_f1" in last):
            run.history.append(_evaluate(run))
        _save(run)
    run.accelerator.wait_for_everyone()
    if wandb_run is not None:
        wandb_run.finish()
    return TrainResult(run.out, run.step, run.history, rate, resumed_from, run.main)
