"""The part of the planned expert that does not depend on the state: cached per song.

A song's fingering plan and its whole-song IK targets depend only on the notes, the hands'
starting pose, the disabled fingers, the IK settings, the expert's code, the MuJoCo release and the numeric paths, not on the episode's
seed or on where a policy left the hands. They are kept in memory within a process (the last
few songs) and on disk under `$RP1M_EXPERT_CACHE` (default `$RP1M_CACHE/expert/`), keyed by a hash of all of those, so K
rollouts of a song cost one precompute and K tracking passes, in this run and the next.
Entries are plain `.npz` arrays, loaded without pickle.
"""

from __future__ import annotations

import hashlib
import os
import zipfile
from collections import OrderedDict
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from rp1m_bench import numerics
from rp1m_bench.atomic import write_file
from rp1m_bench.experts import plan
from rp1m_bench.music.library import cache_dir

MEMORY_ENTRIES = 16
MODES = ("disk", "memory", "off")
_MEMORY: OrderedDict[str, "Precompute"] = OrderedDict()


@dataclass
class Precompute:
    """A song's plan and IK targets, as `PlannedExpert.reset` makes them."""

    plan: plan.Plan
    targets: np.ndarray  # (T, 38) actuator targets
    skipped_keys: np.ndarray  # (T, 88) planned notes the IK left out
    # restrike postures solved so far, {(step, hand, stuck fingers): (19,) targets}: they too
    # depend only on the song, so later rollouts reuse them (kept in memory, not on disk)
    restrikes: dict = field(default_factory=dict)

    def arrays(self) -> dict[str, np.ndarray]:
        return {"finger_of_key": self.plan.finger_of_key, "hand_y": self.plan.hand_y,
                "next_key": self.plan.next_key, "targets": self.targets, "skipped_keys": self.skipped_keys}

    @classmethod
    def from_arrays(cls, a) -> "Precompute":
        return cls(plan.Plan(a["finger_of_key"], a["hand_y"], a["next_key"]), a["targets"], a["skipped_keys"])


def _code_version() -> str:
    """Returns a hash of the source of every module the precompute runs, and of the MuJoCo release
    whose kinematics the IK reads (another release may differ in the last bits)."""
    h = hashlib.sha1(mujoco.__version__.encode())
    for name in ("kinematics.py", "plan.py", "planned.py", "trf.py"):
        h.update((Path(__file__).parent / name).read_bytes())
    return h.hexdigest()


_CODE = _code_version()


def constants(*modules) -> dict[str, str]:
    """Returns the modules' upper-case settings (as their repr), which the key includes, so
    that a setting changed at run time (a test, a study) does not reuse another's entry."""
    return {f"{m.__name__}.{name}": repr(value) for m in modules for name, value in vars(m).items()
            if name.isupper() and isinstance(value, (int, float, tuple, np.ndarray, type(None)))}


def key(notes: np.ndarray, qpos: np.ndarray, points: np.ndarray, disabled: tuple[int, ...],
        settings: dict) -> str:
    """Returns the cache key of a precompute: the notes, the starting pose and key positions,
    the disabled fingers, the expert's IK settings, the code's version and the numeric paths
    this process computes with (`numerics.in_use`: another CPU kind may differ in the last bits)."""
    h = hashlib.sha1((_CODE + numerics.in_use()).encode())
    for array in (np.ascontiguousarray(notes, dtype=bool), qpos, points):
        h.update(repr(array.shape).encode())
        h.update(np.ascontiguousarray(array).tobytes())
    h.update(repr((tuple(sorted(disabled)), sorted(settings.items()))).encode())
    return h.hexdigest()[:24]


def _path(k: str) -> Path:
    return Path(os.environ.get("RP1M_EXPERT_CACHE") or cache_dir() / "expert") / f"{k}.npz"


def load(k: str, mode: str) -> Precompute | None:
    """Returns the cached precompute for key k, or None (never in mode "off")."""
    if mode == "off":
        return None
    if k in _MEMORY:
        _MEMORY.move_to_end(k)
        return _MEMORY[k]
    if mode == "disk":
        try:
            with np.load(_path(k), allow_pickle=False) as a:
                entry = Precompute.from_arrays({name: a[name] for name in a.files})
        except (OSError, KeyError, ValueError, EOFError, zipfile.BadZipFile):  # missing, partial or foreign
            return None
        _remember(k, entry)
        return entry
    return None


def store(k: str, entry: Precompute, mode: str) -> None:
    """Keeps the precompute in memory, and on disk in mode "disk" (written atomically)."""
    if mode == "off":
        return
    _remember(k, entry)
    if mode == "disk":
        def save(tmp: Path) -> None:
            with open(tmp, "wb") as f:  # a file object: np.savez would append .npz to a name
                np.savez(f, **entry.arrays())

        try:
            write_file(_path(k), save)
        except OSError:  # a read-only or full cache only costs the next run the precompute
            pass


def _remember(k: str, entry: Precompute) -> None:
    _MEMORY[k] = entry
    _MEMORY.move_to_end(k)
    while len(_MEMORY) > MEMORY_ENTRIES:
        _MEMORY.popitem(last=False)


def clear_memory() -> None:
    """Forgets the in-memory entries (tests and benchmarks measuring a cold start use it)."""
    _MEMORY.clear()
