"""The RP1M LeRobot features: the paper's 1144-dim observation split into state and environment.

`observation.state` (76) = hand joints 2×23 + fingertip positions 2×15: what the robot knows of itself.
`observation.environment_state` (1068) = piano keys 88 + sustain 1 + goal 11×89: the piano and the music.
Concatenated in that order they are the environment's observation, entry for entry (`to_observation`).
"""

from __future__ import annotations

import functools

import numpy as np

from rp1m_bench.env import FINGER_NAMES, observation_layout
from rp1m_bench.music.library import KEY_NAMES

REPO_ID = "rp1m"
FPS = 20  # 50 ms control steps
ROBOT_TYPE = "bimanual_shadow_hand_piano"
LOOKAHEAD = 10

STATE_PARTS = (
    "rh_shadow_hand/joints_pos", "lh_shadow_hand/joints_pos",
    "rh_shadow_hand/fingertip_positions", "lh_shadow_hand/fingertip_positions",
)
ENVIRONMENT_PARTS = ("piano/state", "piano/sustain_state", "goal")
STATE_DIM, ENVIRONMENT_DIM, ACTION_DIM = 76, 1068, 39
NO_KEY = -1  # fingering entry of a finger that no key was assigned to

# Per-episode columns rp1m adds to lerobot's meta/episodes parquet (see writer.py).
EPISODE_COLUMNS = (
    "rp1m/song_id", "rp1m/piece", "rp1m/chunk", "rp1m/expert", "rp1m/seed",
    "rp1m/precision", "rp1m/recall", "rp1m/f1", "rp1m/sustain_f1", "rp1m/onset_f1",
)


@functools.cache
def _hand_names() -> tuple[tuple[str, ...], tuple[str, ...]]:
    from rp1m_bench.env import build_scene

    def short(name: str) -> str:  # "lh_shadow_hand/forearm_tx" -> "lh_forearm_tx"
        hand, _, leaf = name.partition("_shadow_hand/")
        return leaf if leaf.startswith(f"{hand}_") else f"{hand}_{leaf}"

    scene = build_scene()
    return tuple(map(short, scene.joint_names)), tuple(map(short, scene.actuator_names))


def state_names() -> list[str]:
    joints, _ = _hand_names()
    tips = [f"{hand}_{f}_tip_{axis}" for hand in ("rh", "lh") for f in ("th", "ff", "mf", "rf", "lf")
            for axis in "xyz"]
    return list(joints) + tips


def environment_state_names() -> list[str]:
    keys = [f"key_{name}" for name in KEY_NAMES]
    goal = [f"goal_t{t}_{name}" for t in range(LOOKAHEAD + 1) for name in [*KEY_NAMES, "sustain"]]
    return keys + ["sustain"] + goal


def action_names() -> list[str]:
    _, actuators = _hand_names()
    return list(actuators) + ["sustain"]


@functools.cache
def feature_spec() -> dict:
    """Returns the LeRobot feature spec of the RP1M dataset, with per-dimension names."""
    return {
        "observation.state": {"dtype": "float32", "shape": (STATE_DIM,), "names": state_names()},
        "observation.environment_state": {
            "dtype": "float32", "shape": (ENVIRONMENT_DIM,), "names": environment_state_names(),
        },
        "action": {"dtype": "float32", "shape": (ACTION_DIM,), "names": action_names()},
        "fingering": {"dtype": "int16", "shape": (10,), "names": list(FINGER_NAMES)},
        "next.reward": {"dtype": "float32", "shape": (1,), "names": None},
        "next.done": {"dtype": "bool", "shape": (1,), "names": None},
    }


def _indices(parts: tuple[str, ...]) -> np.ndarray:
    layout = observation_layout(LOOKAHEAD)
    return np.concatenate([np.arange(layout[p].start, layout[p].stop) for p in parts])


STATE_INDEX = _indices(STATE_PARTS)
ENVIRONMENT_INDEX = _indices(ENVIRONMENT_PARTS)
_INVERSE = np.argsort(np.concatenate([STATE_INDEX, ENVIRONMENT_INDEX]))


def split_observation(observation: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Returns (state, environment_state) of observations (..., 1144)."""
    return observation[..., STATE_INDEX], observation[..., ENVIRONMENT_INDEX]


def to_observation(state: np.ndarray, environment_state: np.ndarray) -> np.ndarray:
    """Returns the environment's 1144-dim observation from the two dataset features."""
    return np.concatenate([state, environment_state], axis=-1)[..., _INVERSE]


def episode_arrays(observations: np.ndarray, actions: np.ndarray, fingering: np.ndarray,
                   rewards: np.ndarray) -> dict[str, np.ndarray]:
    """Returns one episode's frames as feature arrays (T rows each), in the dataset's dtypes."""
    state, env_state = split_observation(np.asarray(observations, dtype=np.float32))
    steps = len(actions)
    done = np.zeros((steps, 1), dtype=bool)
    done[-1] = True
    return {
        "observation.state": np.ascontiguousarray(state),
        "observation.environment_state": np.ascontiguousarray(env_state),
        "action": np.asarray(actions, dtype=np.float32),
        "fingering": np.asarray(fingering, dtype=np.int16),
        "next.reward": np.asarray(rewards, dtype=np.float32).reshape(steps, 1),
        "next.done": done,
    }
