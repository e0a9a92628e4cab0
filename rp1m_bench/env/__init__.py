"""The RP1M piano environment: two Shadow hands, 88 keys, one song per episode."""

from rp1m_bench.env.observation import (
    ENVIRONMENT_DIM,
    LOOKAHEAD,
    STATE_DIM,
    observation_layout,
    split_observation,
    to_observation,
)
from rp1m_bench.env.piano_env import FINGERING_REWARDS, EnvConfig, PianoEnv, parse_fingers
from rp1m_bench.env.scene import ACTION_DIM, FINGER_NAMES, N_HAND_ACTUATORS, HandLayout, Scene, build_scene
from rp1m_bench.music.goals import BLACK_KEYS, NUM_KEYS

__all__ = [
    "ACTION_DIM", "BLACK_KEYS", "ENVIRONMENT_DIM", "FINGERING_REWARDS", "FINGER_NAMES", "LOOKAHEAD",
    "NUM_KEYS", "N_HAND_ACTUATORS", "STATE_DIM", "EnvConfig", "HandLayout", "PianoEnv", "Scene",
    "build_scene", "observation_layout", "parse_fingers", "split_observation", "to_observation",
]
