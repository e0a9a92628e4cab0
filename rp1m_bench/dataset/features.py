"""The RP1M LeRobot features: the paper's 1144-dim observation as `observation.state` (76) and
`observation.environment_state` (1068) (the split is the environment's: `rp1m_bench.env.observation`),
the 39-dim action, the fingering the reward found, reward and done, with per-dimension names.
"""

from __future__ import annotations

import functools

import numpy as np

from rp1m_bench.env import (
    ACTION_DIM,
    ENVIRONMENT_DIM,
    FINGER_NAMES,
    LOOKAHEAD,
    STATE_DIM,
    build_scene,
    split_observation,
)
from rp1m_bench.music.library import KEY_NAMES

REPO_ID = "rp1m"
FPS = 20  # 50 ms control steps
ROBOT_TYPE = "bimanual_shadow_hand_piano"
NO_KEY = -1  # fingering entry of a finger that no key was assigned to

# Per-episode columns rp1m adds to lerobot's meta/episodes parquet (see writer.py).
EPISODE_COLUMNS = (
    "rp1m/song_id", "rp1m/piece", "rp1m/chunk", "rp1m/expert", "rp1m/seed",
    "rp1m/precision", "rp1m/recall", "rp1m/f1", "rp1m/sustain_f1", "rp1m/onset_f1",
    "rp1m/dart_noise", "rp1m/transpose", "rp1m/dagger_round", "rp1m/beta", "rp1m/learner",
    "rp1m/numerics",  # the numeric paths the expert computed with (`numerics.in_use`)
)


@functools.cache
def _hand_names() -> tuple[tuple[str, ...], tuple[str, ...]]:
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
        # what was executed: `action` plus DART's noise when the collection used it, else `action`
        "executed_action": {"dtype": "float32", "shape": (ACTION_DIM,), "names": action_names()},
        "fingering": {"dtype": "int16", "shape": (10,), "names": list(FINGER_NAMES)},
        "next.reward": {"dtype": "float32", "shape": (1,), "names": None},
        "next.done": {"dtype": "bool", "shape": (1,), "names": None},
    }


def episode_arrays(observations: np.ndarray, actions: np.ndarray, fingering: np.ndarray,
                   rewards: np.ndarray, executed: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """Returns one episode's frames as feature arrays (T rows each), in the dataset's dtypes:
    `actions` are the labels, `executed` what the environment received (default: the labels)."""
    state, env_state = split_observation(np.asarray(observations, dtype=np.float32))
    steps = len(actions)
    done = np.zeros((steps, 1), dtype=bool)
    done[-1] = True
    return {
        "observation.state": np.ascontiguousarray(state),
        "observation.environment_state": np.ascontiguousarray(env_state),
        "action": np.asarray(actions, dtype=np.float32),
        "executed_action": np.asarray(actions if executed is None else executed, dtype=np.float32),
        "fingering": np.asarray(fingering, dtype=np.int16),
        "next.reward": np.asarray(rewards, dtype=np.float32).reshape(steps, 1),
        "next.done": done,
    }
