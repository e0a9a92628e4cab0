"""RP1M's reward terms: OT fingering, key press, sustain, forearm collision, energy."""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import linear_sum_assignment
from scipy.spatial.distance import cdist

FINGER_CLOSE_ENOUGH_TO_KEY = 0.01  # m
KEY_CLOSE_ENOUGH_TO_PRESSED = 0.05  # normalised key travel
ENERGY_PENALTY_COEF = 5e-3
FOREARM_REWARD = 0.5
_GAUSSIAN_SCALE = math.sqrt(-2.0 * math.log(0.1))  # the value 0.1 at one margin


def tolerance(x, bounds: tuple[float, float], margin: float, sigmoid: str = "gaussian"):
    """Returns dm_control's `rewards.tolerance` (gaussian, value 0.1 at the margin), faster.

    The env calls it thrice a step; dm_control's general version costs more than the rest of
    the reward. tests/test_reward.py pins the two equal.
    """
    assert sigmoid == "gaussian"
    lower, upper = bounds
    x = np.asarray(x, dtype=np.float64)
    d = (np.maximum(lower - x, 0.0) + np.maximum(x - upper, 0.0)) / margin
    return np.exp(-0.5 * (d * _GAUSSIAN_SCALE) ** 2)


def ot_fingering(
    key_points: np.ndarray, fingertips: np.ndarray, finger_ids: np.ndarray
) -> tuple[float, np.ndarray]:
    """Returns (reward, assignment) of the optimal transport between due keys and fingertips.

    key_points: (K, 3) press points of the keys due now; fingertips: (F, 3) positions of the
    fingers that may play, whose finger numbers (0-9) are finger_ids. The assignment is a (K,)
    array of the finger given to each key (-1 when there are more keys than fingers). The reward
    is the mean gaussian tolerance of matched distances, bounds (0, 1 cm), margin 10 cm; 1.0 when
    no key is due.
    """
    if len(key_points) == 0:
        return 1.0, np.zeros(0, dtype=np.int64)
    distances = cdist(key_points, fingertips)
    rows, cols = linear_sum_assignment(distances)
    assignment = np.full(len(key_points), -1, dtype=np.int64)
    assignment[rows] = finger_ids[cols]
    rewards = tolerance(
        distances[rows, cols],
        bounds=(0, FINGER_CLOSE_ENOUGH_TO_KEY),
        margin=FINGER_CLOSE_ENOUGH_TO_KEY * 10,
        sigmoid="gaussian",
    )
    return float(np.mean(rewards)), assignment


def human_fingering(key_points: np.ndarray, fingertips_of_keys: np.ndarray) -> float:
    """Returns RoboPianist's fingering reward for keys given to labelled fingers (0.0 if none)."""
    if len(key_points) == 0:
        return 0.0
    distances = np.linalg.norm(key_points - fingertips_of_keys, axis=1)
    return float(
        np.mean(
            tolerance(
                distances,
                bounds=(0, FINGER_CLOSE_ENOUGH_TO_KEY),
                margin=FINGER_CLOSE_ENOUGH_TO_KEY * 10,
                sigmoid="gaussian",
            )
        )
    )


def key_press(goal_keys: np.ndarray, normalized_state: np.ndarray, activation: np.ndarray) -> float:
    """Returns 0.5·closeness of the due keys to fully down + 0.5 if no other key is down."""
    reward = 0.0
    if goal_keys.any():
        reward += 0.5 * float(
            np.mean(
                tolerance(
                    1.0 - normalized_state[goal_keys],
                    bounds=(0, KEY_CLOSE_ENOUGH_TO_PRESSED),
                    margin=KEY_CLOSE_ENOUGH_TO_PRESSED * 10,
                    sigmoid="gaussian",
                )
            )
        )
    return reward + 0.5 * (1.0 - float(activation[~goal_keys].any()))


def sustain(goal_sustain: float, sustain_active: float) -> float:
    """Returns the closeness of the sustain pedal to its goal."""
    return float(
        tolerance(
            goal_sustain - sustain_active,
            bounds=(0, KEY_CLOSE_ENOUGH_TO_PRESSED),
            margin=KEY_CLOSE_ENOUGH_TO_PRESSED * 10,
            sigmoid="gaussian",
        )
    )


def energy(actuator_force: np.ndarray, actuator_velocity: np.ndarray) -> float:
    """Returns minus the coefficient times the hands' total actuator power."""
    return -ENERGY_PENALTY_COEF * float(np.sum(np.abs(actuator_force) * np.abs(actuator_velocity)))
