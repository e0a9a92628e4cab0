"""Music: pieces from music21, robopianist and users' folders, as per-step goals and songs."""

from rp1m_bench.music.goals import RP1M, GoalSettings, PieceGoals, onsets, piece_goals
from rp1m_bench.music.library import Song, load_piece, load_song, load_songs, parse_song_id, song_summaries
from rp1m_bench.music.sources import corpus_pieces, folder_pieces, load_sequence

__all__ = [
    "RP1M", "GoalSettings", "PieceGoals", "Song", "corpus_pieces", "folder_pieces",
    "load_piece", "load_sequence", "load_song", "load_songs", "onsets", "parse_song_id",
    "piece_goals", "song_summaries",
]
