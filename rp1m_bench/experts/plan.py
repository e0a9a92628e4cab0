"""A fingering and hand-placement plan for a whole song, made before playing it.

Each struck key goes to a hand and a finger: the keys sounding at a step are split between the
hands where it moves them least, each hand's keys go to fingers in keyboard order (thumb inside,
little finger outside; the thumb, which misses most in the simulator, only where it fits clearly
better), and the hand sits where its fingers best cover its keys. Held keys keep
their finger. Idle hands and fingers move early to where they play next.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

RIGHT, LEFT = 0, 1
MAX_SPAN = 0.16  # m between the outermost keys one hand takes
FINGER_COST = np.array([3e-4, 0.0, 0.0, 0.0, 0.0])  # plan cost (m²) of a key given to thumb..little: the thumb misses most


@dataclass(frozen=True)
class Geometry:
    """Where keys and fingers are, in the keyboard's lateral coordinate y (metres)."""

    key_y: np.ndarray  # (88,)
    finger_offset: np.ndarray  # (2, 5): finger y minus hand y, thumb..little, per hand


@dataclass
class Plan:
    """Per step t: the finger playing each key, and each hand's lateral position."""

    finger_of_key: np.ndarray  # (T, 88) int: 0-4 right thumb..little, 5-9 left, -1 none
    hand_y: np.ndarray  # (T, 2) planned lateral position of [right, left] hand
    next_key: np.ndarray  # (T, 10) the key each finger plays now or next, -1 if never again


def _choose(
    keys_y: np.ndarray, offsets: np.ndarray, held: dict[int, int], prev_y: float, keys: list[int],
    allowed: tuple[int, ...],
):
    """Returns (cost, hand y, fingers) for one hand taking `keys` (sorted by y)."""
    n = len(keys)
    if n == 0:
        return 0.0, prev_y, []
    order = [int(f) for f in np.argsort(offsets) if f in allowed]  # fingers in lateral order
    best = (np.inf, prev_y, [])
    for combo in itertools.combinations(range(len(order)), n):
        fingers = [order[c] for c in combo]
        if any(held.get(k, f) != f for k, f in zip(keys, fingers)):
            continue
        target = keys_y - offsets[fingers]
        y = float(np.mean(target)) * 0.9 + 0.1 * prev_y
        cost = float(np.sum((target - y) ** 2)) + 0.02 * (y - prev_y) ** 2 + float(FINGER_COST[fingers].sum())
        if cost < best[0]:
            best = (cost, y, fingers)
    return best


def make_plan(
    notes: np.ndarray,
    geometry: Geometry,
    start_y: tuple[float, float],
    disabled_fingers: tuple[int, ...] = (),
) -> Plan:
    """Returns the plan for a song's (T, 88) goals, using only the fingers not disabled."""
    allowed = [
        tuple(f for f in range(5) if f + 5 * hand not in disabled_fingers) for hand in (RIGHT, LEFT)
    ]
    per_hand = [len(a) for a in allowed]
    steps = len(notes)
    finger_of_key = np.full((steps, 88), -1, dtype=np.int64)
    hand_y = np.full((steps, 2), np.nan)
    current = list(start_y)
    previous = np.zeros(88, dtype=bool)
    for t in range(steps):
        keys = np.flatnonzero(notes[t])
        if len(keys) == 0:
            previous = notes[t]
            continue
        held = {
            int(k): int(finger_of_key[t - 1, k])
            for k in keys
            if t > 0 and previous[k] and finger_of_key[t - 1, k] >= 0
        }
        ys = geometry.key_y[keys]
        order = np.argsort(ys)
        keys, ys = keys[order], ys[order]
        best = None
        for split in range(len(keys) + 1):  # keys[:split] to the left hand
            left, right = list(keys[:split]), list(keys[split:])
            if len(left) > per_hand[LEFT] or len(right) > per_hand[RIGHT]:
                continue
            if any(held.get(k, 5) < 5 for k in left) or any(held.get(k, 0) >= 5 for k in right):
                continue
            penalty = sum(
                10.0 * max(0.0, ys_[-1] - ys_[0] - MAX_SPAN)
                for ys_ in (ys[:split], ys[split:]) if len(ys_)
            )
            held_right = {k: f for k, f in held.items() if f < 5}
            r = _choose(ys[split:], geometry.finger_offset[RIGHT], held_right, current[RIGHT], right, allowed[RIGHT])
            held_left = {k: f - 5 for k, f in held.items() if f >= 5}
            lft = _choose(ys[:split], geometry.finger_offset[LEFT], held_left, current[LEFT], left, allowed[LEFT])
            if not (np.isfinite(r[0]) and np.isfinite(lft[0])):
                continue
            cost = r[0] + lft[0] + penalty + 0.5 * ((r[1] - current[RIGHT]) ** 2 + (lft[1] - current[LEFT]) ** 2)
            if lft[1] > r[1] - 0.05:  # hands must not cross
                cost += 10.0
            if best is None or cost < best[0]:
                best = (cost, r, lft, right, left)
        if best is None:  # more than ten keys, or held keys that leave no split: skip the step
            previous = notes[t]
            continue
        _, r, lft, right, left = best
        for k, f in zip(right, r[2]):
            finger_of_key[t, k] = f
        for k, f in zip(left, lft[2]):
            finger_of_key[t, k] = f + 5
        if right:
            current[RIGHT] = r[1]
            hand_y[t, RIGHT] = r[1]
        if left:
            current[LEFT] = lft[1]
            hand_y[t, LEFT] = lft[1]
        previous = notes[t]
    return Plan(finger_of_key, _fill_ahead(hand_y, start_y), _next_keys(finger_of_key))


def _fill_ahead(hand_y: np.ndarray, start_y) -> np.ndarray:
    """Returns hand positions where idle steps take the next planned position (move early)."""
    out = hand_y.copy()
    for h in range(2):
        nxt = start_y[h]
        last = [i for i in range(len(out)) if not np.isnan(out[i, h])]
        if last:
            nxt = out[last[-1], h]
        for t in range(len(out) - 1, -1, -1):
            if np.isnan(out[t, h]):
                out[t, h] = nxt
            else:
                nxt = out[t, h]
    return out


def _next_keys(finger_of_key: np.ndarray) -> np.ndarray:
    """Returns (T, 10): for each finger the key it plays at t, else the next one it will play."""
    steps = len(finger_of_key)
    out = np.full((steps, 10), -1, dtype=np.int64)
    upcoming = np.full(10, -1, dtype=np.int64)
    for t in range(steps - 1, -1, -1):
        keys = np.flatnonzero(finger_of_key[t] >= 0)
        for k in keys:
            upcoming[finger_of_key[t, k]] = k
        out[t] = upcoming
    return out
