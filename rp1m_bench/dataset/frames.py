"""The training data path: the dataset's frames as contiguous tensors, sampled in whole batches.

`LeRobotDataset.__getitem__` builds one sample at a time in Python (~4,000 samples/s). A policy
needs batches of (observation history, action chunk) windows; `FrameStore` reads the columns once
from the dataset's Arrow table and gathers whole batches by index arithmetic, with lerobot's
`delta_timestamps` semantics: indices outside the episode repeat its first or last frame and are
flagged in `<key>_is_pad`. `tests/test_dataset.py` pins its samples to `LeRobotDataset`'s.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

OBSERVATION_KEYS = ("observation.state", "observation.environment_state")


@dataclass(frozen=True)
class Horizons:
    """Frames per sample: `obs` past observations (ending now) and `pred` actions (starting now)."""

    obs: int = 1
    pred: int = 1

    def obs_offsets(self) -> np.ndarray:
        return np.arange(1 - self.obs, 1)

    def action_offsets(self) -> np.ndarray:
        # lerobot's diffusion policy: actions from the first observation step on, `horizon` of them
        return np.arange(1 - self.obs, 1 - self.obs + self.pred)

    def delta_timestamps(self, fps: int) -> dict[str, list[float]]:
        """Returns the equivalent `LeRobotDataset(delta_timestamps=...)`."""
        out = {k: [float(o) / fps for o in self.obs_offsets()] for k in OBSERVATION_KEYS}
        out["action"] = [float(o) / fps for o in self.action_offsets()]
        return out


def read_columns(dataset, keys, episodes: list[int] | None = None, batch_rows: int = 65_536) -> dict:
    """Returns the chosen columns of a LeRobotDataset's frames as numpy arrays (rows in index order)."""
    import pyarrow as pa

    table = dataset.hf_dataset.with_format("arrow")[:]  # lerobot's memory-mapped Arrow table
    keys = list(keys)
    if episodes is not None:
        wanted = np.isin(np.asarray(table.column("episode_index")), np.asarray(episodes))
        rows = np.flatnonzero(wanted)
    else:
        rows = None
    out = {}
    for key in keys:
        column = table.column(key)
        if rows is not None:
            column = column.take(rows)
        chunks = []
        for chunk in column.chunks:
            if pa.types.is_fixed_size_list(chunk.type):
                width = chunk.type.list_size
                chunks.append(chunk.flatten().to_numpy(zero_copy_only=False).reshape(-1, width))
            else:
                chunks.append(chunk.to_numpy(zero_copy_only=False))
        out[key] = np.concatenate(chunks) if chunks else np.zeros((0,))
    return out


class FrameStore:
    """Frames of a LeRobotDataset (optionally some episodes) as tensors, sampled as windows."""

    def __init__(self, dataset, horizons: Horizons = Horizons(), episodes: list[int] | None = None,
                 keys=(*OBSERVATION_KEYS, "action"), device: str | torch.device = "cpu") -> None:
        cols = read_columns(dataset, [*keys, "episode_index"], episodes)
        self.horizons = horizons
        self.keys = tuple(keys)
        self.data = {k: torch.as_tensor(np.ascontiguousarray(cols[k]), dtype=torch.float32, device=device)
                     for k in keys}
        episode = np.asarray(cols["episode_index"])
        if len(episode) == 0:
            raise ValueError("the dataset has no frames for the chosen episodes")
        starts = np.r_[0, np.flatnonzero(np.diff(episode)) + 1]
        ends = np.r_[starts[1:], len(episode)]
        lengths = ends - starts
        self._first = torch.as_tensor(np.repeat(starts, lengths), device=device)
        self._last = torch.as_tensor(np.repeat(ends - 1, lengths), device=device)
        self.device = device

    def __len__(self) -> int:
        return len(self._first)

    def _window(self, index: torch.Tensor, offsets: np.ndarray) -> tuple[torch.Tensor, torch.Tensor]:
        raw = index[:, None] + torch.as_tensor(offsets, device=index.device)[None]
        clamped = torch.maximum(torch.minimum(raw, self._last[index][:, None]), self._first[index][:, None])
        return clamped, clamped != raw

    def batch(self, index) -> dict[str, torch.Tensor]:
        """Returns the samples at frame rows `index`: observations (B, obs, d), actions (B, pred, 39)."""
        index = torch.as_tensor(index, device=self.device, dtype=torch.long)
        out = {}
        obs_idx, obs_pad = self._window(index, self.horizons.obs_offsets())
        act_idx, act_pad = self._window(index, self.horizons.action_offsets())
        for key, tensor in self.data.items():
            if key == "action":
                out[key] = tensor[act_idx]
                out["action_is_pad"] = act_pad
            else:
                out[key] = tensor[obs_idx]
                out[f"{key}_is_pad"] = obs_pad
        return out
