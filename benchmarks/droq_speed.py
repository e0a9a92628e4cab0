"""DroQ on this CPU: update cost of a naive (one network per critic) vs our fused ensemble, and
environment steps per second of the whole specialist training loop, side by side in one run.

Usage: .venv/bin/python benchmarks/droq_speed.py [--threads 2] [--loop-steps 2000]
Target (issue 3): >= 106 env steps/s per specialist, the paper's GPU rate.
"""

from __future__ import annotations

import argparse
import copy
import json
import sys
import tempfile
import time
import warnings
from pathlib import Path

import torch
from torch import nn
from torch.nn import functional as F

from rp1m_bench import precision
from rp1m_bench.experts.droq.agent import DroQ, DroQConfig
from rp1m_bench.experts.droq.networks import GaussianActor

sys.path.insert(0, str(Path(__file__).resolve().parent))
from record import REPO, provenance  # noqa: E402

warnings.filterwarnings("ignore")


class NaiveDroQ:
    """The textbook layout: one nn.Sequential per critic, looped over."""

    def __init__(self, obs_dim, act_dim, c: DroQConfig) -> None:
        def q():
            layers, fan_in = [], obs_dim + act_dim
            for h in c.hidden_dims:
                layers += [nn.Linear(fan_in, h), nn.Dropout(c.critic_dropout), nn.LayerNorm(h), nn.GELU()]
                fan_in = h
            return nn.Sequential(*layers, nn.Linear(fan_in, 1))

        self.c = c
        self.actor = GaussianActor(obs_dim, act_dim, c.hidden_dims)
        self.critics = nn.ModuleList(q() for _ in range(c.num_critics))
        self.targets = copy.deepcopy(self.critics)
        self.log_alpha = torch.zeros((), requires_grad=True)
        self.opt_a = torch.optim.Adam(self.actor.parameters(), lr=c.actor_lr)
        self.opt_c = torch.optim.Adam(self.critics.parameters(), lr=c.critic_lr)
        self.opt_t = torch.optim.Adam([self.log_alpha], lr=c.temperature_lr)

    def update(self, obs, act, rew, next_obs, discount):
        alpha = self.log_alpha.exp().detach()
        with torch.no_grad():
            na, nlp = self.actor(next_obs)
            x = torch.cat([next_obs, na], -1)
            nq = torch.min(torch.stack([t(x).squeeze(-1) for t in self.targets]), 0).values
            target = rew + self.c.discount * discount * (nq - alpha * nlp)
        x = torch.cat([obs, act], -1)
        loss = sum(F.mse_loss(q(x).squeeze(-1), target) for q in self.critics)
        self.opt_c.zero_grad()
        loss.backward()
        self.opt_c.step()
        a, lp = self.actor(obs)
        x = torch.cat([obs, a], -1)
        qpi = torch.stack([q(x).squeeze(-1) for q in self.critics]).mean(0)
        al = (alpha * lp - qpi).mean()
        self.opt_a.zero_grad()
        al.backward()
        self.opt_a.step()
        tl = -(self.log_alpha * (lp.detach() - 19.5)).mean()
        self.opt_t.zero_grad()
        tl.backward()
        self.opt_t.step()
        with torch.no_grad():
            for p, tp in zip(self.critics.parameters(), self.targets.parameters()):
                tp.lerp_(p, self.c.tau)


def time_updates(agent, batch, n: int) -> float:
    for _ in range(3):
        agent.update(*batch)
    start = time.perf_counter()
    for _ in range(n):
        agent.update(*batch)
    return (time.perf_counter() - start) / n * 1e3


def update_flops(agent, batch) -> float:
    """Returns the matmul FLOPs of one update (forward and backward), by torch's own counter."""
    from torch.utils.flop_counter import FlopCounterMode

    with FlopCounterMode(display=False) as counter:
        agent.update(*batch)
    return float(counter.get_total_flops())


def time_env_steps(agent, steps: int) -> float:
    """Returns ms per environment step with acting (batch 1) and no updates: the loop's floor."""
    from rp1m_bench.actors.specialist import ActionScale
    from rp1m_bench.env import EnvConfig, PianoEnv
    from rp1m_bench.music import load_song

    env = PianoEnv(config=EnvConfig())
    scaler = ActionScale(env)
    env.set_song(load_song("music21:bach/bwv66.6#0"))
    obs = env.reset(0).observation
    start = time.perf_counter()
    for _ in range(steps):
        action = agent.act(obs)
        step = env.step(scaler.to_env(action))
        obs = step.observation
        if step.last():
            obs = env.reset(0).observation
    return (time.perf_counter() - start) / steps * 1e3


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--updates", type=int, default=30)
    parser.add_argument("--loop-steps", type=int, default=1500)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    c = DroQConfig.load()
    obs_dim, act_dim, b = 1144, 39, c.batch_size
    batch = (torch.rand(b, obs_dim), torch.rand(b, act_dim) * 2 - 1, torch.rand(b), torch.rand(b, obs_dim), torch.ones(b))
    fp32, bf16, compiled = (DroQConfig.load(overrides={"precision": p, "compile": k})
                            for p, k in (("fp32", False), ("bf16", False), ("bf16", True)))
    t0 = time.perf_counter()
    DroQ(obs_dim, act_dim, compiled).update(*batch)
    compile_s = time.perf_counter() - t0
    naive = time_updates(NaiveDroQ(obs_dim, act_dim, c), batch, args.updates)
    fused = time_updates(DroQ(obs_dim, act_dim, fp32), batch, args.updates)
    mixed = time_updates(DroQ(obs_dim, act_dim, bf16), batch, args.updates)
    fast = time_updates(DroQ(obs_dim, act_dim, compiled), batch, args.updates)
    naive2 = time_updates(NaiveDroQ(obs_dim, act_dim, c), batch, args.updates)  # interleaved repeats
    fused2 = time_updates(DroQ(obs_dim, act_dim, fp32), batch, args.updates)
    mixed2 = time_updates(DroQ(obs_dim, act_dim, bf16), batch, args.updates)
    fast2 = time_updates(DroQ(obs_dim, act_dim, compiled), batch, args.updates)
    naive, fused, mixed, fast = min(naive, naive2), min(fused, fused2), min(mixed, mixed2), min(fast, fast2)
    print(f"torch {torch.__version__}, {args.threads} threads, batch {b}, obs {obs_dim}, action {act_dim}, "
          f"AMX: {precision.cpu_has_amx()}, precision auto -> {precision.resolve('auto')}")
    print(f"update, naive fp32 (one net per critic): {naive:7.1f} ms")
    print(f"update, fused ensemble fp32:             {fused:7.1f} ms   ({naive / fused:.2f}x)")
    print(f"update, fused ensemble bf16 autocast:    {mixed:7.1f} ms   ({naive / mixed:.2f}x)")
    print(f"update, fused bf16 + torch.compile:      {fast:7.1f} ms   ({naive / fast:.2f}x; "
          f"{mixed / fast:.2f}x eager bf16; compiling took {compile_s:.0f} s)")
    flops = update_flops(DroQ(obs_dim, act_dim, bf16), batch)
    env_ms = time_env_steps(DroQ(obs_dim, act_dim, bf16), 300)
    budget = (1e3 / 106 - env_ms) * c.update_interval
    print(f"work per update: {flops / 1e9:.2f} GFLOP of matmuls; the compiled update runs them at {flops / fast / 1e6:.0f} GFLOP/s")
    print(f"env step + acting alone: {env_ms:.1f} ms (ceiling {1e3 / env_ms:.0f} steps/s with free updates); "
          f"106 steps/s leaves {budget:.1f} ms per update")

    from rp1m_bench.train.specialist import train_specialist

    rates = {}
    for name, compile_ in (("compiled", True), ("eager", False)) * 2:  # interleaved, best of two each
        with tempfile.TemporaryDirectory() as tmp:
            overrides = {"warmup_steps": 200, "buffer_size": 10_000, "compile": compile_}
            t0 = time.perf_counter()
            result = train_specialist("music21:bach/bwv66.6#0", args.loop_steps, Path(tmp), DroQConfig.load(overrides=overrides),
                                      eval_every=10**9, checkpoint_every=10**9, wandb_mode="disabled", progress=False)
            wall = time.perf_counter() - t0
        rates[name] = max(rates.get(name, 0.0), result.env_steps_per_second)
        print(f"training loop ({precision.resolve(c.precision)}, {name}): {result.env_steps_per_second:.0f} env steps/s over "
              f"{args.loop_steps} steps (one update per {c.update_interval} steps after a 200-step warm-up; {wall:.0f} s in all)")
    print(f"compiled vs eager loop: {rates['compiled'] / rates['eager']:.2f}x")
    print(f"ratio to the paper's 106 env steps/s: {rates['compiled'] / 106:.2f} (eager: {rates['eager'] / 106:.2f})")
    out = REPO / "benchmarks" / "results" / "droq_speed.json"
    out.write_text(json.dumps({
        "settings": {**vars(args), "batch": b, "torch": torch.__version__, "amx": precision.cpu_has_amx()},
        "update_ms": {"naive_fp32": naive, "fused_fp32": fused, "fused_bf16": mixed, "fused_bf16_compiled": fast},
        "compile_s": compile_s, "update_gflop": flops / 1e9, "env_step_and_act_ms": env_ms,
        "training_loop_env_steps_per_second": rates, "paper_env_steps_per_second": 106, **provenance()}, indent=1) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
