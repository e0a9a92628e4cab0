"""Policy checkpoints: `model.safetensors` (the weights that act) + `policy.json` (what they are).

`policy.json` holds the policy name, its config, the normalizer statistics, the dataset id and
the training songs: everything needed to rebuild the policy, and nothing executable.
"""

from __future__ import annotations

import json
from pathlib import Path

from safetensors.torch import load_file

from policies import get_policy, make_policy
from policies.base import Policy
from policies.normalizer import Normalizer
from rp1m_bench.checkpoint import state_tensors, write_atomically

MODEL_FILE, META_FILE = "model.safetensors", "policy.json"


class CheckpointError(ValueError):
    pass


def checkpoint_folder(path: str | Path) -> Path:
    """Returns the checkpoint inside a training run folder, or the folder itself if it is one."""
    path = Path(path)
    return path / "checkpoint" if (path / "checkpoint" / META_FILE).exists() else path


def policy_meta(policy: Policy, **extra) -> dict:
    return {
        "format": "rp1m-policy/1", "policy": policy.name, "config": policy.config.to_json(),
        "obs_normalizer": policy.obs_normalizer.to_json(),
        "action_normalizer": policy.action_normalizer.to_json(), **extra,
    }


def save_policy(folder: Path, policy: Policy, weights: dict | None = None, files: dict | None = None,
                **extra) -> None:
    """Writes a checkpoint into `folder`, replacing it atomically: the weights that act (`weights`,
    default the policy's own), the metadata (plus `extra` JSON fields) and any further `files`
    (the trainer's state; see `write_atomically` for what a value may be)."""
    write_atomically(folder, {MODEL_FILE: weights if weights is not None else state_tensors(policy),
                              META_FILE: policy_meta(policy, **extra), **(files or {})})


def read_meta(folder: Path) -> dict:
    """Returns a checkpoint's metadata, or raises CheckpointError saying what is wrong."""
    folder = Path(folder)
    meta_path = folder / META_FILE
    if not meta_path.exists() or not (folder / MODEL_FILE).exists():
        pickles = [p.name for p in folder.glob("*") if p.suffix in (".pt", ".pth", ".pkl", ".ckpt", ".bin")]
        hint = f" (found {pickles}: pickle checkpoints are not loaded)" if pickles else ""
        raise CheckpointError(f"{folder}: no {META_FILE} + {MODEL_FILE}; not an rp1m policy checkpoint{hint}")
    try:
        meta = json.loads(meta_path.read_text())
    except ValueError as exc:
        raise CheckpointError(f"{meta_path}: not valid JSON ({exc})") from None
    if meta.get("format") != "rp1m-policy/1":
        raise CheckpointError(f"{meta_path}: unknown checkpoint format {meta.get('format')!r}")
    return meta


def load_policy(folder: Path, expect: str | None = None, device: str = "cpu") -> tuple[Policy, dict]:
    """Returns (policy in eval mode, metadata) from `folder`; `expect` names the policy it must be."""
    meta = read_meta(folder)
    name = meta.get("policy")
    if expect is not None and name != expect:
        raise CheckpointError(f"{folder}: checkpoint is a {name!r} policy, not {expect!r}")
    config_class, _ = get_policy(name)
    config = config_class.from_dict(meta["config"], name)
    policy = make_policy(name, config, Normalizer.from_json(meta["obs_normalizer"]),
                         Normalizer.from_json(meta["action_normalizer"]))
    tensors = load_file(str(Path(folder) / MODEL_FILE), device=device)
    missing, unexpected = policy.load_state_dict(tensors, strict=False)
    if missing or unexpected:
        raise CheckpointError(f"{folder}: weights do not fit a {name!r} policy (missing {missing[:3]}, "
                              f"unexpected {unexpected[:3]})")
    return policy.to(device).eval(), meta
