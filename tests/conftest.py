import os
import sys
from pathlib import Path

# MuJoCo picks its OpenGL backend at import: offscreen EGL, so that render tests need no display.
if not os.environ.get("DISPLAY"):
    os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np
import pretty_midi
import pytest

sys.path.insert(0, str(Path(__file__).parent))


@pytest.fixture(scope="session", autouse=True)
def _isolated_cache(tmp_path_factory):
    """Tests parse into their own cache, never the user's."""
    os.environ["RP1M_CACHE"] = str(tmp_path_factory.mktemp("rp1m-cache"))


def write_midi(path: Path, notes, sustain=()) -> Path:
    """Writes a one-track piano MIDI file of (pitch, start, end) notes and (time, value) CC64."""
    pm = pretty_midi.PrettyMIDI()
    piano = pretty_midi.Instrument(program=0)
    for pitch, start, end in notes:
        piano.notes.append(pretty_midi.Note(velocity=80, pitch=pitch, start=start, end=end))
    for time, value in sustain:
        piano.control_changes.append(pretty_midi.ControlChange(number=64, value=value, time=time))
    pm.instruments.append(piano)
    path.parent.mkdir(parents=True, exist_ok=True)
    pm.write(str(path))
    return path


@pytest.fixture
def midi_dir(tmp_path) -> Path:
    """A user folder with two good pieces."""
    write_midi(tmp_path / "scale.mid", [(60 + i, 0.4 * i, 0.4 * i + 0.35) for i in range(8)])
    write_midi(tmp_path / "sub" / "chords.mid", [(p, 0.0, 1.0) for p in (48, 52, 55, 60, 64, 67)])
    return tmp_path


@pytest.fixture(scope="session")
def rng():
    return np.random.default_rng(0)


def make_world(base: Path, monkeypatch, collect_songs: bool = True) -> dict:
    """A small benchmark world: a splits file whose pool is three short MIDI melodies (subsets 2
    and 3, the first 2 in-distribution, a fourth melody out-of-distribution), the policy configs,
    and a dataset the training-free expert collected from the pool."""
    import shutil

    import yaml

    from rp1m_bench.dataset import collect

    midi = base / "midi"
    melody = [0, 2, 4, 5, 7, 5, 4, 2]
    for i in range(4):
        write_midi(midi / f"m{i}.mid", [(62 + i + melody[k % 8], 0.5 * k, 0.5 * k + 0.45) for k in range(10)])
    configs = base / "configs"
    shutil.copytree(Path(__file__).parents[1] / "configs" / "policies", configs / "policies")
    splits = {"subsets": [2, 3], "train": [{"id": f"midi:m{i}#0"} for i in range(3)], "ood": [{"id": "midi:m3#0"}]}
    (configs / "splits.yaml").write_text(yaml.safe_dump(splits))
    monkeypatch.setenv("RP1M_CONFIGS", str(configs))
    monkeypatch.setenv("RP1M_MIDI_DIR", str(midi))
    root = base / "lerobot" / "rp1m"
    if collect_songs:
        result = collect([f"midi:m{i}#0" for i in range(3)], rollouts=1, expert="expert", root=root, workers=1,
                         progress=False)
        assert not result.errors
    return {"root": root, "base": base, "midi": midi}
