"""The flat 1144-dim observation: its layout, and its split into the robot's state (76) and the
piano's and the music's (1068), which the dataset stores as two features.

`observation.state` = hand joints 2×23 + fingertip positions 2×15: what the robot knows of itself.
`observation.environment_state` = piano keys 88 + sustain 1 + goal 11×89: the piano and the music.
"""

from __future__ import annotations

import numpy as np

from rp1m_bench.music.goals import NUM_KEYS

LOOKAHEAD = 10  # goal steps beyond the current one (RP1M's)
STATE_PARTS = (
    "rh_shadow_hand/joints_pos", "lh_shadow_hand/joints_pos",
    "rh_shadow_hand/fingertip_positions", "lh_shadow_hand/fingertip_positions",
)
ENVIRONMENT_PARTS = ("piano/state", "piano/sustain_state", "goal")


def observation_layout(n_steps_lookahead: int = LOOKAHEAD) -> dict[str, slice]:
    """Returns the name -> slice map of the flat observation (1144 entries at lookahead 10)."""
    sizes = {
        "goal": (n_steps_lookahead + 1) * (NUM_KEYS + 1),
        "piano/state": NUM_KEYS,
        "piano/sustain_state": 1,
        "rh_shadow_hand/joints_pos": 23,
        "lh_shadow_hand/joints_pos": 23,
        "rh_shadow_hand/fingertip_positions": 15,
        "lh_shadow_hand/fingertip_positions": 15,
    }
    layout, start = {}, 0
    for name, size in sizes.items():
        layout[name] = slice(start, start + size)
        start += size
    return layout


def _indices(parts: tuple[str, ...]) -> np.ndarray:
    layout = observation_layout(LOOKAHEAD)
    return np.concatenate([np.arange(layout[p].start, layout[p].stop) for p in parts])


STATE_INDEX = _indices(STATE_PARTS)
ENVIRONMENT_INDEX = _indices(ENVIRONMENT_PARTS)
STATE_DIM, ENVIRONMENT_DIM = len(STATE_INDEX), len(ENVIRONMENT_INDEX)  # 76, 1068
_INVERSE = np.argsort(np.concatenate([STATE_INDEX, ENVIRONMENT_INDEX]))


def split_observation(observation: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Returns (state, environment_state) of observations (..., 1144)."""
    return observation[..., STATE_INDEX], observation[..., ENVIRONMENT_INDEX]


def to_observation(state: np.ndarray, environment_state: np.ndarray) -> np.ndarray:
    """Returns the environment's 1144-dim observation from the two dataset features."""
    return np.concatenate([state, environment_state], axis=-1)[..., _INVERSE]
