"""A uniform replay buffer in preallocated float32 arrays; saved with safetensors to resume.

Observations are stored once: the next observation of a transition is the observation of the
following slot, except at an episode's end, whose final observation is kept aside. That halves
memory (1M RP1M transitions: 4.6 GB instead of 9.2 GB).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch
from safetensors.numpy import load_file, save_file


class ReplayBuffer:
    """Transitions (obs, action, reward, next_obs, discount); the oldest are overwritten.

    `add` must be called in episode order; `last=True` marks an episode's final transition.
    """

    def __init__(self, capacity: int, obs_dim: int, act_dim: int, seed: int = 0) -> None:
        self.capacity = capacity
        self.obs = np.zeros((capacity, obs_dim), dtype=np.float32)
        self.action = np.zeros((capacity, act_dim), dtype=np.float32)
        self.reward = np.zeros(capacity, dtype=np.float32)
        self.discount = np.zeros(capacity, dtype=np.float32)
        self.last = np.zeros(capacity, dtype=bool)
        self.final_obs: dict[int, np.ndarray] = {}  # slot -> next observation, for episode ends
        self.size = 0
        self.cursor = 0
        self._pending: np.ndarray | None = None  # next_obs of the newest slot, until its successor
        self.rng = np.random.default_rng(seed)

    def add(self, obs, action, reward, next_obs, discount, last: bool = False) -> None:
        i = self.cursor
        self.final_obs.pop(i, None)
        self.obs[i], self.action[i], self.reward[i] = obs, action, reward
        self.discount[i], self.last[i] = discount, last
        if last:
            self.final_obs[i] = np.asarray(next_obs, dtype=np.float32).copy()
        self._pending = None if last else np.asarray(next_obs, dtype=np.float32).copy()
        self.cursor = (i + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)

    def _next_obs(self, idx: np.ndarray) -> np.ndarray:
        out = self.obs[(idx + 1) % self.capacity]
        newest = (self.cursor - 1) % self.capacity
        for j in np.flatnonzero(self.last[idx] | (idx == newest)):
            i = int(idx[j])
            out[j] = self.final_obs[i] if self.last[i] else self._pending
        return out

    def sample(self, batch_size: int) -> tuple[torch.Tensor, ...]:
        """Returns a batch of tensors: obs, action, reward, next_obs, discount."""
        idx = self.rng.integers(0, self.size, batch_size)
        arrays = (self.obs[idx], self.action[idx], self.reward[idx], self._next_obs(idx), self.discount[idx])
        return tuple(torch.from_numpy(np.ascontiguousarray(a)) for a in arrays)

    def save(self, path: Path) -> None:
        n = self.size
        slots = np.array(sorted(self.final_obs), dtype=np.int64)
        finals = np.stack([self.final_obs[int(s)] for s in slots]) if len(slots) else np.zeros((0, self.obs.shape[1]), np.float32)
        pending = self._pending if self._pending is not None else np.zeros(0, np.float32)
        save_file(
            {
                "obs": self.obs[:n], "action": self.action[:n], "reward": self.reward[:n],
                "discount": self.discount[:n], "last": self.last[:n].astype(np.uint8),
                "final_slots": slots, "final_obs": finals, "pending": pending,
                "cursor": np.array([self.cursor], dtype=np.int64),
            },
            str(path),
        )

    def load(self, path: Path) -> None:
        """Restores what `save` wrote. Into a buffer of another capacity (a run resumed to more
        steps sizes its buffer to them), the transitions are laid out oldest first, keeping the
        newest `capacity` of them, so that each slot's successor is still its next observation."""
        data = load_file(str(path))
        n, cursor = len(data["reward"]), int(data["cursor"][0])
        finals = {int(s): o for s, o in zip(data["final_slots"], data["final_obs"])}
        names = ("obs", "action", "reward", "discount", "last")
        if n == self.capacity:  # the saved layout as it is (an exact resume samples the same slots)
            for name in names:
                getattr(self, name)[:n] = data[name]
            self.final_obs, self.size, self.cursor = finals, n, cursor % self.capacity
        else:
            order = (cursor % max(n, 1) + np.arange(n)) % max(n, 1)  # saved slots, oldest first
            keep = order[max(0, n - self.capacity):]
            for name in names:
                getattr(self, name)[: len(keep)] = data[name][keep]
            new_slot = {int(old): new for new, old in enumerate(keep)}
            self.final_obs = {new_slot[s]: o for s, o in finals.items() if s in new_slot}
            self.size, self.cursor = len(keep), len(keep) % self.capacity
        self._pending = data["pending"] if len(data["pending"]) else None
