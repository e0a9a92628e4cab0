"""Pieces become RoboPianist goals; every bad input gets one clear error naming it."""

import numpy as np
import pretty_midi
import pytest
from conftest import write_midi

from rp1m_bench.errors import SongError
from rp1m_bench.music import load_piece, load_song, load_songs, parse_song_id
from rp1m_bench.music.sources import folder_pieces

C4 = 60 - 21  # key number


def test_goals_stretch_restrike_and_sustain(tmp_path):
    write_midi(
        tmp_path / "a.mid",
        [(60, 0.0, 0.4), (60, 0.4, 0.8), (64, 0.8, 1.2)],
        sustain=[(0.2, 127), (0.6, 0)],
    )
    (song,) = load_piece("midi:a", midi_dir=tmp_path)
    assert song.id == "midi:a#0"
    c4 = song.notes[:, C4].astype(int).tolist()
    # stretch 1.25: each 0.4 s note lasts 0.5 s = 10 steps of 50 ms; the re-struck C4 is
    # released for exactly one step at its onset (RoboPianist's rule)
    assert c4[:9] == [1] * 9 and c4[9] == 0 and c4[10:20] == [1] * 10 and not any(c4[20:])
    e4 = np.flatnonzero(song.notes[:, C4 + 4])
    assert e4.tolist() == list(range(19, 30))
    assert song.n_notes == 3
    pedal = np.flatnonzero(song.sustain)
    assert pedal[0] == 4 and len(pedal) == 11 and np.all(np.diff(pedal) == 1)
    assert not song.has_fingering


def test_trim_silence_and_chunks(tmp_path):
    notes = [(48 + (i % 24), 2.0 + 0.5 * i, 2.0 + 0.5 * i + 0.4) for i in range(120)]
    write_midi(tmp_path / "long.mid", notes)
    songs = load_piece("midi:long", midi_dir=tmp_path)
    assert songs[0].notes[0].any(), "leading silence is trimmed"
    total = sum(s.n_steps for s in songs)
    assert [s.n_steps for s in songs] == [550, 550, total - 1100]
    assert [s.id for s in songs] == ["midi:long#0", "midi:long#1", "midi:long#2"]
    assert load_song("midi:long#1", midi_dir=tmp_path).chunk == 1


def test_robopianist_and_music21_sources():
    twinkle = load_song("robopianist:TwinkleTwinkleRousseau#0")
    assert twinkle.n_steps == 197 and twinkle.has_fingering  # FACTS: 197 steps
    chorale = load_song("music21:bach/bwv66.6#0")
    assert chorale.n_steps == 550 and chorale.summary()["key_range"][0].endswith("2")


def _bad_files(folder):
    good = write_midi(folder / "good.mid", [(60, 0.0, 0.5), (62, 0.5, 1.0)])
    data = good.read_bytes()
    (folder / "truncated.mid").write_bytes(data[: len(data) // 2])
    (folder / "corrupt.mid").write_bytes(b"RIFF this is no midi file at all" * 10)
    (folder / "empty.mid").write_bytes(b"")
    silent = pretty_midi.PrettyMIDI()
    silent.instruments.append(pretty_midi.Instrument(program=0))
    silent.write(str(folder / "silent.mid"))
    write_midi(folder / "low.mid", [(10, 0.0, 0.5), (60, 0.5, 1.0)])


@pytest.mark.parametrize(
    "name, problem",
    [
        ("truncated", "not a readable MIDI file"),
        ("corrupt", "not a readable MIDI file"),
        ("empty", "is empty"),
        ("silent", "contains no notes"),
        ("low", r"outside the 88 piano keys .*pitches \[10\]"),
    ],
)
def test_bad_files_raise_one_clear_error(tmp_path, name, problem):
    _bad_files(tmp_path)
    with pytest.raises(SongError, match=problem) as info:
        load_song(f"midi:{name}#0", midi_dir=tmp_path)
    assert str(info.value).startswith(f"midi:{name}")


@pytest.mark.parametrize(
    "song_id, problem",
    [
        ("music21:bach/nope#0", "no score or MIDI file named 'bach/nope'"),
        ("robopianist:Nope#0", "unknown robopianist piece"),
        ("spotify:abc#0", "unknown piece id"),
        ("music21:bach/bwv66.6", "song ids are '<piece>#<chunk>'"),
        ("music21:bach/bwv66.6#9", r"piece has 2 chunk\(s\): use #0 to #1"),
        ("midi:x#0", "midi: ids need a folder"),
    ],
)
def test_bad_song_ids(song_id, problem, monkeypatch):
    monkeypatch.delenv("RP1M_MIDI_DIR", raising=False)
    with pytest.raises(SongError, match=problem):
        load_song(song_id)


def test_a_bad_song_in_a_batch_fails_that_song_only(tmp_path):
    _bad_files(tmp_path)
    ids = [f"midi:{n}#0" for n in ("good", "truncated", "low")] + ["robopianist:TwinkleTwinkleRousseau#0"]
    songs, errors = load_songs(ids, midi_dir=tmp_path)
    assert [s.id for s in songs] == ["midi:good#0", "robopianist:TwinkleTwinkleRousseau#0"]
    assert set(errors) == {"midi:truncated#0", "midi:low#0"}


def test_empty_folder(tmp_path):
    with pytest.raises(SongError, match="contains no MIDI"):
        folder_pieces(tmp_path)
    with pytest.raises(SongError, match="is not a folder"):
        folder_pieces(tmp_path / "missing")


def test_parse_song_id():
    assert parse_song_id("music21:bach/bwv66.6#3") == ("music21:bach/bwv66.6", 3)
    assert parse_song_id("midi:a#b#2") == ("midi:a#b", 2)


def test_cache_survives_a_torn_file(tmp_path):
    write_midi(tmp_path / "a.mid", [(60, 0.0, 0.5)])
    first = load_song("midi:a#0", midi_dir=tmp_path)
    from rp1m_bench.music.library import cache_dir

    for f in (cache_dir() / "pieces").glob("*.npz"):
        f.write_bytes(b"torn")
    again = load_song("midi:a#0", midi_dir=tmp_path)
    np.testing.assert_array_equal(first.notes, again.notes)


def test_musicxml_in_a_user_folder(tmp_path):
    from music21 import note, stream

    score = stream.Stream([note.Note(p, quarterLength=1.0) for p in ("C4", "E4", "G4", "C5")])
    score.write("musicxml", fp=str(tmp_path / "arpeggio.musicxml"))
    assert folder_pieces(tmp_path) == ["midi:arpeggio"]
    (song,) = load_piece("midi:arpeggio", midi_dir=tmp_path)
    assert song.n_notes == 4 and song.summary()["key_range"] == ["C4", "C5"]
