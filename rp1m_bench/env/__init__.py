"""The RP1M piano environment: two Shadow hands, 88 keys, one song per episode."""

from rp1m_bench.env.piano_env import (
    ACTION_DIM,
    FINGERING_REWARDS,
    EnvConfig,
    PianoEnv,
    observation_layout,
    parse_fingers,
)
from rp1m_bench.env.scene import FINGER_NAMES, Scene, build_scene

__all__ = [
    "ACTION_DIM", "FINGERING_REWARDS", "FINGER_NAMES", "EnvConfig", "PianoEnv", "Scene",
    "build_scene", "observation_layout", "parse_fingers",
]
