"""OT-DroQ specialists: the paper's per-song RL experts (needs the `rl` extra: torch)."""
