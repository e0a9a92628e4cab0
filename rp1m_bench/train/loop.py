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
from safetensors.torch import load_file

from rp1m_bench import precision
from rp1m_bench.errors import Rp1mError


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
    from rp1m_bench.dataset import dataset_root, episodes_table
    from rp1m_bench.music.splits import split_songs, subsets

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


def train(settings: TrainSettings) -> TrainResult:
    """Trains (or resumes) a policy on the RP1M dataset; returns where it went and its history."""
    from diffusers.optimization import get_scheduler
    from diffusers.training_utils import EMAModel

    from policies import make_config, make_policy
    from policies.checkpoint import CheckpointError, policy_meta, read_meta
    from policies.normalizer import Normalizer
    from rp1m_bench.checkpoint import load_optimizer, optimizer_tensors, state_tensors, write_atomically
    from rp1m_bench.dataset import open_dataset
    from rp1m_bench.dataset.frames import FrameStore, Horizons

    from accelerate import Accelerator

    device = pick_device(settings.device)
    accelerator = Accelerator(cpu=device == "cpu")
    rank, world = accelerator.process_index, accelerator.num_processes
    main = accelerator.is_main_process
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
    resume = (ckpt / "training_state.json").exists()
    if resume:
        meta = read_meta(ckpt)
        if meta["policy"] != settings.policy:
            raise CheckpointError(f"{out} holds a {meta['policy']!r} run, not {settings.policy!r}; use another --out")
        same_config = meta["config"] == json.loads(json.dumps(config.to_json()))
        if not same_config or meta["training_songs"] != songs or meta["seed"] != settings.seed:
            raise CheckpointError(f"{out} holds a run with other settings (config, songs or seed); use another --out")
    torch.manual_seed(settings.seed + rank)  # per-process noise (diffusion, dropout)
    np.random.seed((settings.seed + rank) % 2**32)
    generator = torch.Generator().manual_seed(settings.seed)  # the same batches on every process
    dataset = open_dataset(settings.root, settings.repo_id)
    store = FrameStore(dataset, Horizons(config.n_obs_steps, config.horizon), episodes, device=device)
    if resume:
        obs_norm = Normalizer.from_json(meta["obs_normalizer"])
        act_norm = Normalizer.from_json(meta["action_normalizer"])
    else:
        obs_all = torch.cat([store.data["observation.state"], store.data["observation.environment_state"]], -1)
        obs_norm, act_norm = Normalizer.fit(obs_all.cpu()), Normalizer.fit(store.data["action"].cpu())
    policy = make_policy(settings.policy, config, obs_norm, act_norm).to(device)
    fit_info = {} if resume else policy.fit_data(act_norm(store.data["action"].cpu()), generator)
    opt_class = torch.optim.AdamW if config.optimizer == "adamw" else torch.optim.Adam
    optimizer = opt_class(policy.parameter_groups(), lr=config.lr, betas=config.betas)
    scheduler = get_scheduler(config.lr_scheduler, optimizer, num_warmup_steps=config.lr_warmup_steps,
                              num_training_steps=settings.steps)
    ema = EMAModel(policy.parameters(), decay=0.9999, min_decay=0.0, use_ema_warmup=True, inv_gamma=1.0,
                   power=config.ema_power) if config.ema_power > 0 else None
    step, history = 0, []
    if resume:
        tensors = load_file(str(ckpt / "training_state.safetensors"))
        state = json.loads((ckpt / "training_state.json").read_text())
        policy.load_state_dict({k[6:]: v for k, v in tensors.items() if k.startswith("model.")})
        load_optimizer(optimizer, tensors, "optim", state["optimizer"]["param_groups"])
        scheduler.load_state_dict(state["scheduler"])
        if ema is not None:
            ema.load_state_dict({**state["ema"], "shadow_params": [tensors[f"ema.{i}"] for i in range(state["ema_count"])]})
        torch.set_rng_state(tensors["rng.torch"])
        generator.set_state(tensors["rng.generator"])
        step, history = state["step"], state["history"]
        fit_info = state.get("fit_info", {})
    resumed_from = step
    extra = {"dataset": dataset_id, "dataset_root": str(dataset.root), "training_songs": songs,
             "episodes": len(episodes), "frames": len(store), "min_f1": settings.min_f1, "seed": settings.seed}

    def save() -> None:
        acting = state_tensors(policy)
        if ema is not None:  # the EMA weights act; the raw ones keep training
            shadow = dict(zip([n for n, _ in policy.named_parameters()], ema.shadow_params))
            acting.update({n: p.detach().contiguous().clone() for n, p in shadow.items()})
        tensors = {f"model.{k}": v for k, v in state_tensors(policy).items()}
        opt_tensors, param_groups = optimizer_tensors(optimizer, "optim")
        opt_meta = {"param_groups": param_groups}
        tensors.update(opt_tensors)
        ema_meta = {}
        if ema is not None:
            ema_state = ema.state_dict()
            for i, p in enumerate(ema_state.pop("shadow_params")):
                tensors[f"ema.{i}"] = p.detach().contiguous().clone()
            ema_meta = ema_state
        tensors["rng.torch"] = torch.get_rng_state()
        tensors["rng.generator"] = generator.get_state()
        write_atomically(ckpt, {
            "model.safetensors": {k: v.cpu() for k, v in acting.items()},
            "policy.json": policy_meta(policy, step=step, **extra),
            "training_state.safetensors": {k: v.detach().cpu().contiguous() for k, v in tensors.items()},
            "training_state.json": {"step": step, "history": history, "optimizer": opt_meta,
                                    "scheduler": scheduler.state_dict(), "ema": ema_meta,
                                    "ema_count": len(ema.shadow_params) if ema is not None else 0,
                                    "fit_info": fit_info, "settings": {**asdict(settings), "out": str(out),
                                                                       "root": str(settings.root)}},
        })
        (out / "history.json").write_text(json.dumps(history, indent=1))

    def evaluate_now() -> dict:
        from rp1m_bench.evaluation import evaluate, mean_metrics
        from rp1m_bench.music.splits import split_songs

        save()
        ids = split_songs("id")[: settings.eval_songs]
        results = evaluate(f"policy:{ckpt}", ids, seed=settings.seed, workers=settings.eval_workers, progress=False)
        scores = mean_metrics(results)
        return {"step": step, "eval_f1": scores.get("f1"), "eval_onset_f1": scores.get("onset_f1"),
                "eval_songs": len(ids), "eval_errors": [r.error for r in results if r.error]}

    out.mkdir(parents=True, exist_ok=True)
    run = _wandb(settings, out, {"policy": settings.policy, **config.to_json(), **extra}) if main else None
    bar = None
    loss_fn = accelerator.prepare(_Loss(policy)) if world > 1 else _Loss(policy)
    if settings.progress and main:
        from tqdm import tqdm

        bar = tqdm(total=settings.steps, initial=step, desc=f"train {settings.policy} on {settings.songs} songs",
                   unit="step", smoothing=0.05)
    policy.train()
    started, first = time.perf_counter(), step
    running: dict[str, float] = {}
    while step < settings.steps:
        index = torch.randint(0, len(store), (config.batch_size,), generator=generator)[rank::world].to(device)
        obs, actions = policy.training_batch(store.batch(index))
        with precision.autocast(mixed, device):
            loss, logs = loss_fn(obs, actions)
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        if config.grad_clip_norm > 0:
            torch.nn.utils.clip_grad_norm_(policy.parameters(), config.grad_clip_norm)
        optimizer.step()
        scheduler.step()
        if ema is not None:
            ema.step(policy.parameters())
        step += 1
        for k, v in {"loss": float(loss.detach()), **logs}.items():
            running[k] = running.get(k, 0.0) + v
        if bar is not None:
            bar.update(1)
        if step % settings.log_every == 0 or step == settings.steps:
            n = settings.log_every if step % settings.log_every == 0 else step % settings.log_every
            if world > 1:  # the mean over processes
                values = accelerator.reduce(torch.tensor(list(running.values()), device=device), "mean")
                running = dict(zip(running, values.tolist()))
            entry = {"step": step, **{k: v / n for k, v in running.items()}, "lr": scheduler.get_last_lr()[0]}
            running.clear()
            history.append(entry)
            if bar is not None:
                bar.set_postfix(loss=f"{entry['loss']:.4f}")
            if run is not None:
                run.log(entry, step=step)
        if settings.eval_every and step % settings.eval_every == 0 and step < settings.steps:
            if main:
                policy.eval()
                history.append(evaluate_now())
                policy.train()
                if run is not None:
                    run.log(history[-1], step=step)
            accelerator.wait_for_everyone()
        elif step % settings.save_every == 0:
            if main:
                save()
            accelerator.wait_for_everyone()
    rate = (step - first) * config.batch_size / max(time.perf_counter() - started, 1e-9)
    if bar is not None:
        bar.close()
    policy.eval()
    if main:
        if settings.eval_songs > 0 and not (history and history[-1].get("step") == step and "eval_f1" in history[-1]):
            history.append(evaluate_now())
        save()
    accelerator.wait_for_everyone()
    if run is not None:
        run.finish()
    return TrainResult(out, step, history, rate, resumed_from, main)
