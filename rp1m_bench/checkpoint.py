"""Checkpoint helpers shared by specialists and policies: safetensors + JSON, written atomically."""

from __future__ import annotations

import json
from pathlib import Path

import torch
from safetensors.torch import save_file

from rp1m_bench.atomic import staging, swap_in


def state_tensors(module: torch.nn.Module) -> dict[str, torch.Tensor]:
    """Returns the module's state dict as contiguous tensors that safetensors can store."""
    return {k: v.detach().contiguous().clone() for k, v in module.state_dict().items()}


def write_atomically(folder: Path, files: dict[str, object]) -> None:
    """Writes `files` into `folder`, replacing it with `atomic.swap_in`: a kill at any moment leaves
    a whole folder, the new or the previous one (`atomic.recover`). Each value is a tensor dict
    (`*.safetensors`), a function that writes the file given its path, or something JSON-able."""
    folder = Path(folder)
    tmp = staging(folder)
    tmp.mkdir(parents=True)
    for name, content in files.items():
        if callable(content):
            content(tmp / name)
        elif name.endswith(".safetensors"):
            save_file(content, str(tmp / name))
        else:
            (tmp / name).write_text(json.dumps(content, indent=1))
    swap_in(tmp, folder)


def optimizer_tensors(opt: torch.optim.Optimizer, prefix: str) -> tuple[dict[str, torch.Tensor], list[dict]]:
    """Returns the optimiser's per-parameter state as `{prefix}.{param}.{name}` tensors, and its
    param groups (JSON-able: learning rates, betas, parameter ids)."""
    state = opt.state_dict()
    tensors = {}
    for pid, entry in state["state"].items():
        for key, value in entry.items():
            value = torch.as_tensor(value)
            tensors[f"{prefix}.{pid}.{key}"] = (value.reshape(-1) if key == "step" else value).detach().clone()
    return tensors, state["param_groups"]


def load_optimizer(
    opt: torch.optim.Optimizer, tensors: dict[str, torch.Tensor], prefix: str,
    param_groups: list[dict] | None = None,
) -> None:
    """Restores what `optimizer_tensors` returned (the optimiser's own param groups by default)."""
    state: dict[int, dict] = {}
    for key, value in tensors.items():
        if key.startswith(prefix + "."):
            pid, name = key[len(prefix) + 1 :].split(".", 1)
            state.setdefault(int(pid), {})[name] = value.reshape(()) if name == "step" else value
    groups = param_groups if param_groups is not None else opt.state_dict()["param_groups"]
    opt.load_state_dict({"state": state, "param_groups": groups})
