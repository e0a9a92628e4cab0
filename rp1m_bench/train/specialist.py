"""Train one OT-DroQ specialist on one song, with periodic evaluation and resumable checkpoints.

Layout of `out/`: `checkpoint/` (agent.safetensors, replay.safetensors, state.json: the newest
resumable state, written atomically), `history.json` (evaluations), `specialist.safetensors` +
`specialist.json` (the actor alone, for `--actor specialist:out/`).
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from safetensors.torch import load_file, save_file

from rp1m_bench.actors.specialist import META_FILE, WEIGHTS_FILE, ActionScale, GreedyActor
from rp1m_bench.atomic import recover, write_json
from rp1m_bench.checkpoint import write_atomically
from rp1m_bench.env import EnvConfig, PianoEnv
from rp1m_bench.errors import Rp1mError
from rp1m_bench.evaluation.metrics import rollout_metrics
from rp1m_bench.experts.droq.agent import DroQ, DroQConfig
from rp1m_bench.experts.droq.replay import ReplayBuffer
from rp1m_bench.parallel import fan_out
from rp1m_bench.play import rollout


@dataclass
class SpecialistResult:
    song: str
    steps: int
    history: list[dict]
    out: Path
    env_steps_per_second: float


def _evaluate(env: PianoEnv, agent: DroQ, seed: int) -> dict:
    episode = rollout(env, GreedyActor(agent), seed)
    return {**rollout_metrics(episode), "return": float(episode.rewards.sum())}


def train_specialist(
    song: str,
    steps: int,
    out: Path,
    config: DroQConfig | None = None,
    seed: int = 0,
    fingering_reward: str = "ot",
    eval_every: int = 10_000,
    checkpoint_every: int = 10_000,
    wandb_mode: str = "offline",
    progress: bool = True,
    threads: int | None = None,
) -> SpecialistResult:
    """Trains (or resumes, when `out/checkpoint` exists) a specialist to `steps` env steps.

    `threads` caps torch's threads (several specialists on one machine: 1 each).
    """
    if threads:
        torch.set_num_threads(threads)
    config = config or DroQConfig.load()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    env = PianoEnv(song, EnvConfig(fingering_reward=fingering_reward), seed=seed)
    scale = ActionScale(env)
    obs_dim, act_dim = env.observation_spec().shape[0], env.action_spec().shape[0]
    agent = DroQ(obs_dim, act_dim, config, seed)
    buffer = ReplayBuffer(min(config.buffer_size, max(steps, 1)), obs_dim, act_dim, seed)
    rng = np.random.default_rng(seed)
    ckpt = out / "checkpoint"
    state = _resume(ckpt, song, fingering_reward, agent, buffer, rng)
    run = _wandb(wandb_mode, out, song, config, fingering_reward)
    step = state["step"]
    ts = env.reset(seed=int(rng.integers(2**31)))
    bar = _bar(progress, song, steps, step)
    start, start_step = time.perf_counter(), step
    compiling = config.compile
    while step < steps:
        obs = ts.observation
        if step < config.warmup_steps:
            action = rng.uniform(-1, 1, act_dim)
        else:
            action = agent.act(obs)
        ts = env.step(scale.to_env(action))
        buffer.add(obs, action, ts.reward, ts.observation, ts.discount, last=ts.last())
        step += 1
        if ts.last():
            state["episode"] += 1
            ts = env.reset(seed=int(rng.integers(2**31)))
        if step >= config.warmup_steps and step % config.update_interval == 0:
            if compiling and progress:
                from tqdm import tqdm

                tqdm.write("compiling the DroQ update (torch.compile: ~30 s, once per process)")
            compiling = False
            metrics = agent.update(*buffer.sample(config.batch_size))
            if run is not None and step % 1000 == 0:
                run.log(metrics, step=step)
        if step % eval_every == 0 or step == steps:
            result = {"step": step, **_evaluate(PianoEnv(song, env.config, scene=env.scene), agent, seed)}
            state["history"].append(result)
            if run is not None:
                run.log({f"eval/{k}": v for k, v in result.items() if k != "step"}, step=step)
        if step % checkpoint_every == 0 or step == steps:
            state.update(step=step, song=song, fingering_reward=fingering_reward,
                         rng=rng.bit_generator.state, buffer_rng=buffer.rng.bit_generator.state,
                         config=config.to_json(), seed=seed)
            _save_checkpoint(ckpt, agent, buffer, state)
        bar(step)
    rate = (step - start_step) / max(time.perf_counter() - start, 1e-9)
    _write_specialist(out, agent, {"song": song, "steps": step, "seed": seed, "fingering_reward": fingering_reward,
                                   "config": config.to_json(), "obs_dim": obs_dim, "act_dim": act_dim})
    write_json(out / "history.json", state["history"])
    if run is not None:
        run.finish()
    return SpecialistResult(song, step, state["history"], out, rate)


def train_specialists(
    songs: list[str],
    steps: int,
    out: Path,
    reward: str = "ot",
    seed: int = 0,
    overrides: dict | None = None,
    eval_every: int = 10_000,
    wandb_mode: str = "offline",
    ray_address: str | None = None,
) -> dict[str, dict]:
    """Trains one specialist per song (in `out/<song>`), locally or one Ray task per song."""
    config = DroQConfig.load(overrides=overrides)
    folders = {song: Path(out) / song.replace(":", "_").replace("/", "_").replace("#", "-") for song in songs}
    if len(songs) == 1 and ray_address is None:
        folders = {songs[0]: Path(out)}

    def one(song: str) -> dict:
        result = train_specialist(
            song, steps, folders[song], config, seed, reward, eval_every, wandb_mode=wandb_mode,
            progress=ray_address is None, threads=1 if ray_address else None,
        )
        last = result.history[-1] if result.history else {}
        return {"out": str(result.out), "steps": result.steps, "f1": last.get("f1"),
                "env_steps_per_second": result.env_steps_per_second}

    if ray_address is None:
        return {song: one(song) for song in songs}
    results = {}
    for song, done in fan_out(one, {song: (song,) for song in songs}, ray_address=ray_address):
        # one failed song does not stop the others
        results[song] = {"error": str(done).splitlines()[-1]} if isinstance(done, Exception) else done
    return {song: results[song] for song in songs}


def _resume(ckpt: Path, song: str, fingering_reward: str, agent: DroQ, buffer: ReplayBuffer,
            rng: np.random.Generator) -> dict:
    """Returns the training state, restored into agent, buffer and RNGs from `ckpt` when it holds one."""
    recover(ckpt)  # a kill between the two renames of a save
    if not (ckpt / "state.json").is_file():
        return {"step": 0, "episode": 0, "history": []}
    state = json.loads((ckpt / "state.json").read_text())
    if state["song"] != song or state["fingering_reward"] != fingering_reward:
        raise Rp1mError(f"{ckpt.parent}: holds a run of {state['song']} ({state['fingering_reward']}); use another --out")
    tensors = load_file(str(ckpt / "agent.safetensors"))
    agent.load_tensors(tensors)
    buffer.load(ckpt / "replay.safetensors")
    rng.bit_generator.state = state["rng"]
    buffer.rng.bit_generator.state = state["buffer_rng"]
    torch.set_rng_state(tensors["torch_rng"])
    return state


def _write_specialist(out: Path, agent: DroQ, meta: dict) -> None:
    """Writes the actor alone (what `--actor specialist:DIR` loads)."""
    save_file({k: v.contiguous() for k, v in agent.actor.state_dict().items()}, str(out / WEIGHTS_FILE))
    write_json(out / META_FILE, meta)


def _save_checkpoint(ckpt: Path, agent: DroQ, buffer: ReplayBuffer, state: dict) -> None:
    tensors = agent.tensors()
    tensors["torch_rng"] = torch.get_rng_state()
    write_atomically(ckpt, {"agent.safetensors": tensors, "replay.safetensors": buffer.save, "state.json": state})


def _wandb(mode: str, out: Path, song: str, config: DroQConfig, reward: str):
    if mode == "disabled":
        return None
    try:
        import wandb
    except ImportError:
        return None
    return wandb.init(project="rp1m-specialists", name=f"{song}-{reward}", dir=str(out), mode=mode,
                      config={**config.to_json(), "song": song, "fingering_reward": reward}, reinit=True)


def _bar(enabled: bool, song: str, total: int, done: int):
    if not enabled:
        return lambda step: None
    from tqdm import tqdm

    bar = tqdm(total=total, initial=done, desc=f"specialist {song}", unit="step", smoothing=0.05)

    def update(step: int) -> None:
        bar.update(step - bar.n)
        if step >= total:
            bar.close()

    return update
