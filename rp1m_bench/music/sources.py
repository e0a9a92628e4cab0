"""Where pieces come from: music21's corpus, robopianist's MIDI files, and users' folders.

A piece id is `<source>:<name>`:
- `music21:bach/bwv66.6` — a score in music21's corpus (path below the corpus, no extension);
- `robopianist:TwinkleTwinkleRousseau` — a piece robopianist ships (with human fingering);
- `midi:etudes/op10-1` — a MIDI or MusicXML file below a user's folder (`midi_dir`);
- a path to a `.mid`/`.midi`/MusicXML file.
"""

from __future__ import annotations

import functools
import os
from pathlib import Path

import music21
from note_seq import midi_io, music_pb2

from rp1m_bench.errors import SongError

MIDI_SUFFIXES = (".mid", ".midi")
SCORE_SUFFIXES = (".mxl", ".musicxml", ".xml", ".krn", ".abc")
MUSIC21_ROOT = Path(music21.__file__).parent / "corpus"
MIDI_DIR_ENV = "RP1M_MIDI_DIR"


def _robopianist_pieces() -> dict:
    from robopianist.music import library

    return library.MIDI_NAME_TO_CALLABLE


def default_midi_dir() -> Path | None:
    """Returns the user's MIDI folder from $RP1M_MIDI_DIR, if set."""
    value = os.environ.get(MIDI_DIR_ENV)
    return Path(value) if value else None


def piece_file(piece: str, midi_dir: Path | None = None) -> Path | None:
    """Returns the file a piece id reads (None for programmatic robopianist pieces)."""
    source, _, name = piece.partition(":")
    if source == "robopianist":
        if name not in _robopianist_pieces():
            raise SongError(
                piece, f"unknown robopianist piece; known: {sorted(_robopianist_pieces())}"
            )
        return None
    if source == "music21":
        return _find(MUSIC21_ROOT, name, SCORE_SUFFIXES + MIDI_SUFFIXES, piece)
    if source == "midi":
        folder = midi_dir or default_midi_dir()
        if folder is None:
            raise SongError(piece, f"midi: ids need a folder: pass --midi-dir or set ${MIDI_DIR_ENV}")
        return _find(Path(folder), name, MIDI_SUFFIXES + SCORE_SUFFIXES, piece)
    path = Path(piece)
    if path.suffix.lower() in MIDI_SUFFIXES + SCORE_SUFFIXES:
        if not path.is_file():
            raise SongError(piece, "no such file")
        return path
    raise SongError(
        piece, "unknown piece id: expected music21:<path>, robopianist:<name>, midi:<name> or a file"
    )


def _find(root: Path, name: str, suffixes: tuple[str, ...], piece: str) -> Path:
    base = root / name
    for suffix in suffixes:
        candidate = base.with_name(base.name + suffix)
        if candidate.is_file():
            return candidate
    raise SongError(piece, f"no score or MIDI file named {name!r} under {root}")


def load_sequence(piece: str, midi_dir: Path | None = None) -> music_pb2.NoteSequence:
    """Returns the piece as a NoteSequence (drum notes dropped); raises SongError when unreadable."""
    path = piece_file(piece, midi_dir)
    if path is None:
        seq = _robopianist_pieces()[piece.partition(":")[2]]().seq
    elif path.suffix.lower() in MIDI_SUFFIXES:
        seq = _read_midi(path, piece)
    else:
        seq = _read_score(path, piece)
    kept = [n for n in seq.notes if not n.is_drum]
    if len(kept) != len(seq.notes):
        del seq.notes[:]
        seq.notes.extend(kept)
    return seq


def _read_midi(path: Path, piece: str) -> music_pb2.NoteSequence:
    data = path.read_bytes()
    if not data:
        raise SongError(piece, f"{path} is empty")
    try:
        return midi_io.midi_to_note_sequence(data)
    except Exception as exc:  # mido/pretty_midi raise many types for truncated or corrupt files
        raise SongError(piece, f"{path} is not a readable MIDI file ({type(exc).__name__}: {exc})") from exc


def _read_score(path: Path, piece: str) -> music_pb2.NoteSequence:
    from music21 import converter, repeat
    from music21.midi import translate

    try:
        score = converter.parse(str(path))
    except Exception as exc:
        raise SongError(piece, f"{path} could not be parsed by music21 ({type(exc).__name__}: {exc})") from exc
    if isinstance(score, music21.stream.Opus):
        raise SongError(piece, f"{path} holds several scores (an opus); name one file per piece")
    try:
        midi = translate.music21ObjectToMidiFile(score)
    except repeat.ExpanderException:
        # Badly formed repeat marks: play the score straight through instead of failing.
        for kind in ("Repeat", "RepeatExpression", "RepeatBracket"):
            for element in list(score.recurse().getElementsByClass(kind)):
                element.activeSite.remove(element)
        try:
            midi = translate.music21ObjectToMidiFile(score)
        except Exception as exc:
            raise SongError(piece, f"{path}: music21 cannot render its repeats ({exc})") from exc
    except Exception as exc:
        raise SongError(piece, f"{path}: music21 cannot convert it to MIDI ({type(exc).__name__}: {exc})") from exc
    return midi_io.midi_to_note_sequence(midi.writestr())


@functools.lru_cache(maxsize=1)
def _corpus_files() -> tuple[str, ...]:
    return tuple(
        sorted(
            {
                path.relative_to(MUSIC21_ROOT).with_suffix("").as_posix()
                for path in MUSIC21_ROOT.rglob("*")
                if path.suffix.lower() in SCORE_SUFFIXES + MIDI_SUFFIXES and path.is_file()
            }
        )
    )


def corpus_pieces(prefix: str) -> list[str]:
    """Returns the music21 piece ids whose corpus path starts with `prefix` (e.g. 'bach/')."""
    return [f"music21:{rel}" for rel in _corpus_files() if rel.startswith(prefix)]


def folder_pieces(folder: Path) -> list[str]:
    """Returns `midi:` ids for every MIDI or MusicXML file below a user's folder."""
    folder = Path(folder)
    if not folder.is_dir():
        raise SongError(str(folder), "is not a folder")
    ids = sorted(
        f"midi:{p.relative_to(folder).with_suffix('').as_posix()}"
        for p in folder.rglob("*")
        if p.is_file() and p.suffix.lower() in MIDI_SUFFIXES + (".mxl", ".musicxml", ".xml")
    )
    if not ids:
        raise SongError(str(folder), "contains no MIDI (.mid/.midi) or MusicXML files")
    return ids


def fingerprint(piece: str, midi_dir: Path | None = None) -> str:
    """Returns a string that changes when the piece's source file changes."""
    path = piece_file(piece, midi_dir)
    if path is None:
        import robopianist

        return f"robopianist-{getattr(robopianist, '__version__', '?')}"
    stat = path.stat()
    return f"{path.resolve()}:{stat.st_size}:{stat.st_mtime_ns}"
