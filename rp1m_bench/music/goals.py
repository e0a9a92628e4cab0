"""Per-control-step goals from a NoteSequence, exactly as RoboPianist computes them."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from note_seq import music_pb2, sequences_lib
from robopianist.music import midi_file

from rp1m_bench.errors import SongError

NUM_KEYS = 88
MIN_PITCH = 21  # A0
MAX_PITCH = 108  # C8
# key k's pitch class, from A0 = key 0: A, A#, B, C, C#, D, D#, E, F, F#, G, G#
BLACK_KEYS = np.array([k % 12 in (1, 4, 6, 9, 11) for k in range(NUM_KEYS)])


@dataclass(frozen=True)
class GoalSettings:
    """How a piece becomes goals: RP1M's settings."""

    control_timestep: float = 0.05
    stretch: float = 1.25
    trim_silence: bool = True
    chunk_steps: int = 550

    def key(self) -> str:
        """Returns a string that changes whenever the goals would."""
        return f"dt{self.control_timestep}-s{self.stretch}-t{int(self.trim_silence)}"


RP1M = GoalSettings()


@dataclass(frozen=True)
class PieceGoals:
    """A whole piece as per-step goals.

    notes[t, k] is True when key k must be down at step t; a re-struck note is absent for one
    step at its onset (RoboPianist's rule), so it must be released first. fingering[t, k] is the
    human finger (0-4 right thumb..little, 5-9 left) where the source has fingering, else -1.
    """

    notes: np.ndarray  # (T, 88) bool
    sustain: np.ndarray  # (T,) bool
    fingering: np.ndarray  # (T, 88) int8

    def __len__(self) -> int:
        return len(self.notes)


def validate_sequence(seq: music_pb2.NoteSequence, source: str) -> None:
    """Raises SongError when the sequence has no notes or notes outside the 88 keys."""
    if not seq.notes:
        raise SongError(source, "contains no notes")
    bad = sorted({n.pitch for n in seq.notes if not MIN_PITCH <= n.pitch <= MAX_PITCH})
    if bad:
        raise SongError(
            source,
            f"has notes outside the 88 piano keys (MIDI {MIN_PITCH}-{MAX_PITCH}): "
            f"pitches {bad[:10]}{' ...' if len(bad) > 10 else ''}",
        )


def _trim_silence(seq: music_pb2.NoteSequence) -> music_pb2.NoteSequence:
    # RoboPianist trims from notes[0].start_time to notes[-1].end_time, which assumes notes are
    # stored in time order; multi-track files are not, so use the true first onset / last offset.
    start = min(n.start_time for n in seq.notes)
    end = max(n.end_time for n in seq.notes)
    return sequences_lib.extract_subsequence(seq, start_time=start, end_time=end)


def piece_goals(
    seq: music_pb2.NoteSequence, source: str, settings: GoalSettings = RP1M
) -> PieceGoals:
    """Returns the piece's goals; raises SongError naming `source` when it has none."""
    validate_sequence(seq, source)
    # RoboPianist's rule: `part` carries fingering only when it is set on some notes.
    has_fingering = midi_file.MidiFile(seq=seq).has_fingering()
    seq = midi_file.MidiFile(seq=seq).stretch(settings.stretch).seq
    if settings.trim_silence:
        seq = _trim_silence(seq)
    # RoboPianist's own trajectory code, so goals and the metric's ground truth match it exactly.
    traj = midi_file.NoteTrajectory.from_midi(
        midi_file.MidiFile(seq=seq), settings.control_timestep
    )
    steps = len(traj.notes)
    notes = np.zeros((steps, NUM_KEYS), dtype=bool)
    fingering = np.full((steps, NUM_KEYS), -1, dtype=np.int8)
    for t, step_notes in enumerate(traj.notes):
        for note in step_notes:
            notes[t, note.key] = True
            if has_fingering:
                fingering[t, note.key] = note.fingering
    if not notes.any():
        raise SongError(source, "no note lasts long enough to be played")
    return PieceGoals(notes=notes, sustain=np.asarray(traj.sustains, dtype=bool), fingering=fingering)


def onsets(notes: np.ndarray) -> np.ndarray:
    """Returns (T, 88) bool: the steps where each key must go down (a note starts)."""
    previous = np.zeros_like(notes)
    previous[1:] = notes[:-1]
    return notes & ~previous
