import os
import sys
from pathlib import Path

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
