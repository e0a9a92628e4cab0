"""`rp1m-bench convert --zarr PATH`: data in the RP1M authors' zarr layout into the RP1M LeRobot features.

Their layout: one group per task named `<env-name>_<idx>`, each holding arrays shaped
(num_traj, ep_len, dim): `actions` (39), `goals` (11×89 with lookahead, or 89 for the current step
only), `hand_fingertips` (30), `hand_joints` (46), `piano_states` (88 normalized key positions,
optionally + 1 sustain state). What the layout lacks is derived, never invented: a goal without
lookahead is shifted within the trajectory (zeros after the end, as the environment does); a
missing sustain state is the previous action's sustain command (what the environment observes); each episode's F1
is computed from the key positions (a key is down within 0.5° of its maximum, RoboPianist's rule)
against the goal's current step. Fingering and reward are not in the layout: fingering is -1
(none) and reward 0, and `rp1m/expert` says `converted`.
"""

from __future__ import annotations

import re
import shutil
import uuid
from pathlib import Path

import numpy as np

from rp1m_bench.atomic import swap_in
from rp1m_bench.dataset import features as F
from rp1m_bench.dataset.collect import default_root
from rp1m_bench.dataset.writer import create_writer
from rp1m_bench.env.scene import key_down_fraction
from rp1m_bench.errors import Rp1mError
from rp1m_bench.evaluation.metrics import episode_metrics
from rp1m_bench.progress import progress_bar

ARRAYS = ("actions", "goals", "hand_fingertips", "hand_joints", "piano_states")
_GROUP = re.compile(r"^(?P<env>.+)_(?P<idx>\d+)$")
STEP = F.LOOKAHEAD + 1
GOAL = 89


def _goals(goals: np.ndarray, group: str) -> np.ndarray:
    n, t, d = goals.shape
    if d == STEP * GOAL:
        return goals
    if d != GOAL:
        raise Rp1mError(f"{group}/goals: last dimension {d}, expected {STEP * GOAL} (11×89) or {GOAL}")
    out = np.zeros((n, t, STEP, GOAL), dtype=goals.dtype)
    for k in range(STEP):
        out[:, : t - k, k] = goals[:, k:]
    return out.reshape(n, t, STEP * GOAL)


def _piano(piano: np.ndarray, actions: np.ndarray, group: str) -> np.ndarray:
    if piano.shape[-1] == 89:
        return piano
    if piano.shape[-1] != 88:
        raise Rp1mError(f"{group}/piano_states: last dimension {piano.shape[-1]}, expected 88 or 89")
    sustain = np.zeros(piano.shape[:2] + (1,), dtype=piano.dtype)
    sustain[:, 1:, 0] = actions[:, :-1, -1]  # the environment observes the pedal's command
    return np.concatenate([piano, sustain], axis=-1)


def read_group(group, name: str) -> dict[str, np.ndarray]:
    """Returns a task group's arrays, checked for presence and consistent shapes."""
    missing = [a for a in ARRAYS if a not in group]
    if missing:
        raise Rp1mError(f"{name}: missing arrays {missing} (expected {list(ARRAYS)})")
    arrays = {a: np.asarray(group[a][...]) for a in ARRAYS}
    dims = {"actions": 39, "hand_fingertips": 30, "hand_joints": 46}
    shape = arrays["actions"].shape[:2]
    for a, value in arrays.items():
        if value.ndim != 3 or value.shape[:2] != shape:
            raise Rp1mError(f"{name}/{a}: shape {value.shape}, expected (num_traj, ep_len, dim) = {shape} + (dim,)")
        if a in dims and value.shape[-1] != dims[a]:
            raise Rp1mError(f"{name}/{a}: last dimension {value.shape[-1]}, expected {dims[a]}")
    return arrays


def group_episodes(arrays: dict[str, np.ndarray], name: str, down: np.ndarray):
    """Yields (feature arrays, f1 metrics) for each trajectory of a task group."""
    actions = arrays["actions"].astype(np.float32)
    goals = _goals(arrays["goals"].astype(np.float32), name)
    piano = _piano(arrays["piano_states"].astype(np.float32), actions, name)
    joints, tips = arrays["hand_joints"].astype(np.float32), arrays["hand_fingertips"].astype(np.float32)
    for i in range(len(actions)):
        state = np.concatenate([joints[i], tips[i]], axis=-1)
        env_state = np.concatenate([piano[i], goals[i]], axis=-1)
        steps = len(state)
        done = np.zeros((steps, 1), dtype=bool)
        done[-1] = True
        frames = {
            "observation.state": state, "observation.environment_state": env_state,
            "action": actions[i], "executed_action": actions[i],
            "fingering": np.full((steps, 10), F.NO_KEY, dtype=np.int16),
            "next.reward": np.zeros((steps, 1), dtype=np.float32), "next.done": done,
        }
        # The key state observed at t+1 is what action t pressed; the goal at t is what it asked for.
        # The last action's keys are never observed, so the episode is scored on its first T-1 steps.
        scores = episode_metrics(
            piano[i, 1:, :88] >= down, goals[i, :-1, :88] > 0.5,
            piano[i, 1:, 88] >= 0.5, goals[i, :-1, 88] > 0.5, 1.0 / F.FPS,
        )
        yield frames, scores


def convert_zarr(path: Path, root: Path | None = None, repo_id: str = F.REPO_ID,
                 progress: bool = True) -> dict:
    """Writes the zarr data at `path` as a LeRobotDataset at `root`; returns counts and errors by group."""
    import zarr


    path = Path(path)
    try:
        store = zarr.open_group(str(path), mode="r")
    except Exception as exc:
        raise Rp1mError(f"{path}: not a zarr group ({type(exc).__name__}: {exc})") from exc
    names = sorted((n for n in store.group_keys() if _GROUP.match(n)),
                   key=lambda n: (_GROUP.match(n)["env"], int(_GROUP.match(n)["idx"])))
    if not names:
        raise Rp1mError(f"{path}: no task groups named <env-name>_<idx>")
    root = Path(root) if root else default_root(repo_id)
    if root.exists() and any(root.iterdir()):
        raise Rp1mError(f"{root} already exists; pass --root to write the converted dataset elsewhere")
    if root.exists():
        root.rmdir()
    tmp = root.with_name(f".{root.name}.converting-{uuid.uuid4().hex[:8]}")
    writer = create_writer(tmp, repo_id)
    down = key_down_fraction()
    errors, episodes, frames = {}, 0, 0
    try:
        with progress_bar(progress, f"convert {len(names)} groups", len(names)) as advance:
            for name in names:
                try:
                    arrays = read_group(store[name], name)
                    for arrays_i, scores in group_episodes(arrays, name, down):
                        meta = {
                            "rp1m/song_id": name, "rp1m/piece": _GROUP.match(name)["env"],
                            "rp1m/chunk": int(_GROUP.match(name)["idx"]),
                            "rp1m/expert": f"converted:{path.name}", "rp1m/seed": -1,
                            "rp1m/precision": scores["precision"], "rp1m/recall": scores["recall"],
                            "rp1m/f1": scores["f1"], "rp1m/sustain_f1": scores["sustain_f1"],
                            "rp1m/onset_f1": scores["onset_f1"], "rp1m/dart_noise": 0.0, "rp1m/transpose": 0,
                            "rp1m/dagger_round": -1, "rp1m/beta": 1.0, "rp1m/learner": "",
                            "rp1m/numerics": "",
                        }
                        writer.write_episode(arrays_i, task=name, metadata=meta)
                        episodes += 1
                        frames += len(arrays_i["action"])
                except Rp1mError as exc:
                    errors[name] = str(exc)
                advance()
        writer.finalize()
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    if episodes == 0:
        shutil.rmtree(tmp, ignore_errors=True)
        raise Rp1mError(f"{path}: no group could be converted: {errors}")
    swap_in(tmp, root)  # nothing is there (checked above): one rename
    return {"root": str(root), "groups": len(names) - len(errors), "episodes": episodes,
            "frames": frames, "errors": errors}
