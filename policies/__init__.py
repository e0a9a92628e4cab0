"""Imitation-learning policies (BC-MLP, BeT, DP-U, DP-T) and their one registry.

The policies are built in a later stage of the project (issue 5); until then the registry is
empty and `get_policy` says so.
"""

from __future__ import annotations

REGISTRY: dict[str, tuple[type, type]] = {}


def get_policy(name: str) -> tuple[type, type]:
    """Returns (config class, policy class) registered under `name`."""
    if name not in REGISTRY:
        known = sorted(REGISTRY) or "none yet"
        raise KeyError(f"unknown policy {name!r}; registered: {known}")
    return REGISTRY[name]
