"""`policy:DIR[,inference=ddim,steps=10]`: a trained policy as an actor for the shared evaluator.

Keeps the last `n_obs_steps` observations (the first one repeated at an episode's start, as in
training, where windows before the start repeat the first frame) and a queue of the
`n_action_steps` actions of the last predicted chunk; predicts again when the queue is empty.
"""

from __future__ import annotations

from collections import deque
from pathlib import Path

import numpy as np
import torch

from policies.checkpoint import CheckpointError, checkpoint_folder, load_policy
from rp1m_bench.env import split_observation
from rp1m_bench.errors import ActorError


class PolicyActor:
    """A policy checkpoint acting one step at a time (see the module docstring)."""

    def __init__(self, path: str | Path, inference: str | None = None, steps: int | None = None,
                 device: str = "cpu") -> None:
        try:
            self.policy, self.meta = load_policy(checkpoint_folder(path), device=device)
        except CheckpointError as exc:
            raise ActorError(str(exc)) from None
        if inference is not None:
            if not hasattr(self.policy, "set_inference"):
                raise ActorError(f"{path}: a {self.policy.name} policy has no inference modes")
            self.policy.set_inference(inference, steps)
        self.name = f"policy:{path}"
        self.device = device
        self._history: deque = deque(maxlen=self.policy.config.n_obs_steps)
        self._queue: deque = deque()

    def reset(self, env, seed: int) -> None:
        self._history.clear()
        self._queue.clear()
        self._generator = torch.Generator(device=self.device).manual_seed(int(seed))

    def act(self, observation: np.ndarray) -> np.ndarray:
        state, env_state = split_observation(np.asarray(observation, dtype=np.float32))
        obs = np.concatenate([state, env_state])
        if not self._history:
            self._history.extend([obs] * self._history.maxlen)
        else:
            self._history.append(obs)
        if not self._queue:
            batch = torch.as_tensor(np.stack(self._history), device=self.device)[None]
            chunk = self.policy.predict_action_chunk(batch, self._generator)[0]
            self._queue.extend(chunk.cpu().numpy().astype(np.float64))
        return self._queue.popleft()


def make_policy_actor(arg: str) -> PolicyActor:
    """Parses `DIR[,inference=ddim,steps=10,device=cpu]`."""
    if not arg:
        raise ActorError("policy actors need a checkpoint: --actor policy:runs/dp-t")
    path, *items = arg.split(",")
    options = dict(item.split("=", 1) for item in items if "=" in item)
    unknown = set(options) - {"inference", "steps", "device"}
    if unknown:
        raise ActorError(f"policy actor options are inference=, steps=, device=; got {sorted(unknown)}")
    steps = int(options["steps"]) if "steps" in options else None
    return PolicyActor(path, options.get("inference"), steps, options.get("device", "cpu"))
