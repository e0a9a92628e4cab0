"""Songs: 550-step chunks of pieces, with stable ids `<piece>#<chunk>`, cached on disk."""

from __future__ import annotations

import hashlib
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable

import numpy as np
from robopianist.music.constants import KEY_NUMBER_TO_NOTE_NAME

from rp1m_bench.atomic import write_file
from rp1m_bench.errors import Rp1mError, SongError
from rp1m_bench.music import goals as goals_lib
from rp1m_bench.music import sources
from rp1m_bench.music.goals import RP1M, GoalSettings, PieceGoals
from rp1m_bench.music.splits import split_songs

_CACHE_VERSION = "1"

KEY_NAMES = [KEY_NUMBER_TO_NOTE_NAME[k] for k in range(goals_lib.NUM_KEYS)]


@dataclass(frozen=True)
class Song:
    """One episode's worth of music: a chunk of a piece as per-step goals."""

    id: str
    piece: str
    chunk: int
    notes: np.ndarray  # (T, 88) bool: keys that must be down at each step
    sustain: np.ndarray  # (T,) bool: sustain pedal down
    fingering: np.ndarray  # (T, 88) int8: human finger 0-9, or -1
    control_timestep: float = RP1M.control_timestep

    @property
    def n_steps(self) -> int:
        return len(self.notes)

    @property
    def duration(self) -> float:
        """Returns the song's length in seconds of simulated time."""
        return self.n_steps * self.control_timestep

    @property
    def n_notes(self) -> int:
        """Returns the number of key strikes the song asks for."""
        return int(goals_lib.onsets(self.notes).sum())

    @property
    def key_range(self) -> tuple[int, int]:
        """Returns the lowest and highest key (0 = A0) the song uses."""
        keys = np.flatnonzero(self.notes.any(axis=0))
        return (int(keys[0]), int(keys[-1])) if keys.size else (-1, -1)

    @property
    def has_fingering(self) -> bool:
        return bool((self.fingering >= 0).any())

    def summary(self) -> dict:
        """Returns a JSON-ready description: id, duration, note count, key range."""
        lo, hi = self.key_range
        return {
            "id": self.id,
            "piece": self.piece,
            "chunk": self.chunk,
            "steps": self.n_steps,
            "duration_s": round(self.duration, 2),
            "notes": self.n_notes,
            "key_range": [KEY_NAMES[lo], KEY_NAMES[hi]] if lo >= 0 else [],
            "max_simultaneous": int(self.notes.sum(axis=1).max()),
            "human_fingering": self.has_fingering,
        }

    def transpositions(self, limit: int) -> list[int]:
        """Returns the shifts in semitones within ±limit that keep every note on the 88 keys."""
        lo, hi = self.key_range
        if lo < 0:
            return [0]
        return [k for k in range(-limit, limit + 1) if lo + k >= 0 and hi + k < goals_lib.NUM_KEYS]

    def transposed(self, semitones: int) -> "Song":
        """Returns the song `semitones` higher (lower when negative), with the same id; SongError when
        a note would leave the keyboard."""
        if semitones == 0:
            return self
        if semitones not in self.transpositions(abs(semitones)):
            raise SongError(self.id, f"transposed by {semitones:+d} semitones it leaves the 88 keys "
                                     f"(it spans keys {self.key_range[0]}-{self.key_range[1]})")

        def shift(a: np.ndarray, fill) -> np.ndarray:
            out = np.full_like(a, fill)
            if semitones > 0:
                out[:, semitones:] = a[:, :-semitones]
            else:
                out[:, :semitones] = a[:, -semitones:]
            return out

        return Song(self.id, self.piece, self.chunk, shift(self.notes, False), self.sustain,
                    shift(self.fingering, -1), self.control_timestep)


def parse_song_id(song_id: str) -> tuple[str, int]:
    """Returns (piece id, chunk index) of `piece#chunk`; raises SongError otherwise."""
    piece, sep, chunk = song_id.rpartition("#")
    if not sep or not piece or not chunk.isdigit():
        raise SongError(song_id, "song ids are '<piece>#<chunk>', for example music21:bach/bwv66.6#0")
    return piece, int(chunk)


def cache_dir() -> Path:
    """Returns the folder where parsed pieces are cached ($RP1M_CACHE or ~/.cache/rp1m-bench)."""
    return Path(os.environ.get("RP1M_CACHE", Path.home() / ".cache" / "rp1m-bench"))


def load_piece_goals(
    piece: str, settings: GoalSettings = RP1M, midi_dir: Path | None = None
) -> PieceGoals:
    """Returns the goals of a whole piece, from the cache when its source is unchanged."""
    key = "|".join([_CACHE_VERSION, piece, sources.fingerprint(piece, midi_dir), settings.key()])
    path = cache_dir() / "pieces" / (hashlib.sha1(key.encode()).hexdigest() + ".npz")
    if path.is_file():
        try:
            with np.load(path) as data:
                return PieceGoals(
                    notes=data["notes"], sustain=data["sustain"], fingering=data["fingering"]
                )
        except Exception:  # a torn cache file is rebuilt, never trusted
            path.unlink(missing_ok=True)
    try:
        goals = goals_lib.piece_goals(sources.load_sequence(piece, midi_dir), piece, settings)
    except SongError:
        raise
    except Exception as exc:  # whatever a parser throws, the batch must go on without this piece
        raise SongError(piece, f"could not be turned into goals ({type(exc).__name__}: {exc})") from exc
    def save(tmp: Path) -> None:
        with open(tmp, "wb") as f:  # a file object: np.savez_compressed would append .npz to a name
            np.savez_compressed(f, notes=goals.notes, sustain=goals.sustain, fingering=goals.fingering)

    write_file(path, save)
    return goals


def chunk_piece(piece: str, goals: PieceGoals, settings: GoalSettings = RP1M) -> list[Song]:
    """Returns the piece cut into consecutive chunks of `settings.chunk_steps` steps."""
    n = settings.chunk_steps
    return [
        Song(
            id=f"{piece}#{i}",
            piece=piece,
            chunk=i,
            notes=goals.notes[start : start + n],
            sustain=goals.sustain[start : start + n],
            fingering=goals.fingering[start : start + n],
            control_timestep=settings.control_timestep,
        )
        for i, start in enumerate(range(0, len(goals), n))
    ]


def load_piece(piece: str, settings: GoalSettings = RP1M, midi_dir: Path | None = None) -> list[Song]:
    """Returns every chunk of a piece as songs."""
    return chunk_piece(piece, load_piece_goals(piece, settings, midi_dir), settings)


def load_song(song_id: str, settings: GoalSettings = RP1M, midi_dir: Path | None = None) -> Song:
    """Returns the song `<piece>#<chunk>`; raises SongError naming the id when it cannot."""
    piece, chunk = parse_song_id(song_id)
    return _pick_chunk(song_id, load_piece(piece, settings, midi_dir), chunk)


def _pick_chunk(song_id: str, songs: list[Song], chunk: int) -> Song:
    if chunk >= len(songs):
        raise SongError(song_id, f"piece has {len(songs)} chunk(s): use #0 to #{len(songs) - 1}")
    song = songs[chunk]
    if not song.notes.any():
        raise SongError(song_id, "this chunk is silent: nothing to play")
    return song


def load_songs(
    song_ids: Iterable[str], settings: GoalSettings = RP1M, midi_dir: Path | None = None
) -> tuple[list[Song], dict[str, str]]:
    """Returns the songs that load and, for each one that does not, its error message."""
    songs, errors, pieces = [], {}, {}
    for song_id in song_ids:
        try:
            piece, chunk = parse_song_id(song_id)
            if piece not in pieces:
                try:
                    pieces[piece] = load_piece(piece, settings, midi_dir)
                except SongError as exc:
                    pieces[piece] = exc
            if isinstance(pieces[piece], SongError):
                raise pieces[piece]
            songs.append(_pick_chunk(song_id, pieces[piece], chunk))
        except SongError as exc:
            errors[song_id] = str(exc)
    return songs, errors


def song_summaries(
    split: str | None = None,
    subset: int | None = None,
    song_ids: list[str] | None = None,
    midi_dir: Path | None = None,
) -> tuple[list[dict], dict[str, str]]:
    """Returns (summaries of the songs asked for, errors by input) for a split, ids or a folder."""
    if midi_dir is not None and not song_ids:
        rows, errors = [], {}
        for piece in sources.folder_pieces(midi_dir):
            try:
                rows += [s.summary() for s in load_piece(piece, midi_dir=midi_dir) if s.notes.any()]
            except Rp1mError as exc:
                errors[piece] = str(exc)
        return rows, errors
    ids = song_ids or split_songs(split or "train", subset)
    songs, errors = load_songs(ids, midi_dir=midi_dir)
    return [s.summary() for s in songs], errors
