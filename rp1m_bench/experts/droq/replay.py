"""A uniform replay buffer in preallocated float32 arrays; saved with safetensors to resume."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch
from safetensors.numpy import load_file, save_file


class ReplayBuffer:
    """Transitions (obs, action, reward, next_obs, discount); the oldest are overwritten."""

    def __init__(self, capacity: int, obs_dim: int, act_dim: int, seed: int = 0) -> None:
        self.capacity = capacity
        self.obs = np.zeros((capacity, obs_dim), dtype=np.float32)
        self.next_obs = np.zeros((capacity, obs_dim), dtype=np.float32)
        self.action = np.zeros((capacity, act_dim), dtype=np.float32)
        self.reward = np.zeros(capacity, dtype=np.float32)
        self.discount = np.zeros(capacity, dtype=np.float32)
        self.size = 0
        self.cursor = 0
        self.rng = np.random.default_rng(seed)

    def add(self, obs, action, reward, next_obs, discount) -> None:
        i = self.cursor
        self.obs[i], self.action[i], self.reward[i] = obs, action, reward
        self.next_obs[i], self.discount[i] = next_obs, discount
        self.cursor = (i + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)

    def sample(self, batch_size: int) -> tuple[torch.Tensor, ...]:
        """Returns a batch of tensors: obs, action, reward, next_obs, discount."""
        idx = self.rng.integers(0, self.size, batch_size)
        return tuple(
            torch.from_numpy(a[idx]) for a in (self.obs, self.action, self.reward, self.next_obs, self.discount)
        )

    def save(self, path: Path) -> None:
        n = self.size
        save_file(
            {
                "obs": self.obs[:n], "next_obs": self.next_obs[:n], "action": self.action[:n],
                "reward": self.reward[:n], "discount": self.discount[:n],
                "cursor": np.array([self.cursor], dtype=np.int64),
            },
            str(path),
        )

    def load(self, path: Path) -> None:
        data = load_file(str(path))
        n = len(data["reward"])
        for name in ("obs", "next_obs", "action", "reward", "discount"):
            getattr(self, name)[:n] = data[name]
        self.size, self.cursor = n, int(data["cursor"][0])
