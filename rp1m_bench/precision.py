"""Mixed precision for training: bfloat16 matmuls where the hardware makes them fast.

On CPUs with AMX (Intel Sapphire Rapids and later) oneDNN runs bfloat16 matmuls 4-7x faster than
float32 (`benchmarks/droq_speed.py`, `benchmarks/policy_speed.py`); without AMX they are slower, so
"auto" keeps float32 there. Weights, optimiser state and losses stay float32 (autocast).
"""

from __future__ import annotations

import contextlib
from functools import lru_cache
from pathlib import Path

import torch

CHOICES = ("auto", "fp32", "bf16")


@lru_cache(maxsize=1)
def cpu_has_amx() -> bool:
    """Returns True when the CPU advertises AMX bfloat16 tiles (Linux /proc/cpuinfo)."""
    try:
        return "amx_bf16" in Path("/proc/cpuinfo").read_text()
    except OSError:
        return False


def resolve(precision: str, device: str = "cpu") -> str:
    """Returns "fp32" or "bf16" for a requested precision on a device ("cpu" or "cuda")."""
    if precision not in CHOICES:
        raise ValueError(f"precision must be one of {CHOICES}, got {precision!r}")
    if precision != "auto":
        return precision
    if device.startswith("cuda"):
        return "bf16" if torch.cuda.is_bf16_supported() else "fp32"
    return "bf16" if cpu_has_amx() else "fp32"


def autocast(precision: str, device: str = "cpu"):
    """Returns a context manager running matmuls in bfloat16 when `precision` resolves to bf16."""
    if resolve(precision, device) != "bf16":
        return contextlib.nullcontext()
    return torch.autocast(device_type=device.split(":")[0], dtype=torch.bfloat16)
