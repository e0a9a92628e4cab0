"""The benchmark splits: sizes, nesting, and OOD pieces never seen in training."""

import pytest

from rp1m_bench.errors import Rp1mError
from rp1m_bench.music import load_songs, parse_song_id
from rp1m_bench.music.selection import OOD_PIECES, playable
from rp1m_bench.music.splits import split_songs, subsets


def test_sizes_and_nesting():
    train = split_songs("train")
    assert len(train) == 150 == len(set(train))
    assert subsets() == (12, 25, 50, 100, 150)
    for n in subsets():
        assert split_songs("train", n) == train[:n]
    assert split_songs("id") == train[:12]
    assert train[0] == "robopianist:TwinkleTwinkleRousseau#0"
    assert len(split_songs("ood")) == 20 == len(set(split_songs("ood")))


def test_ood_pieces_are_disjoint_from_the_training_pool():
    train_pieces = {parse_song_id(s)[0] for s in split_songs("train")}
    ood_pieces = {parse_song_id(s)[0] for s in split_songs("ood")}
    assert ood_pieces <= set(OOD_PIECES)
    assert not train_pieces & set(OOD_PIECES)
    assert len(ood_pieces) >= 8  # diverse: many composers, not one long piece


def test_bad_split_arguments():
    with pytest.raises(Rp1mError, match="nested sizes"):
        split_songs("train", 13)
    with pytest.raises(Rp1mError, match="train split only"):
        split_songs("ood", 12)
    with pytest.raises(Rp1mError, match="unknown split"):
        split_songs("test")


def test_ood_songs_load_and_are_playable():
    songs, errors = load_songs(split_songs("ood"))
    assert not errors and len(songs) == 20
    assert all(playable(s) for s in songs)


@pytest.mark.slow
def test_every_training_song_loads_and_is_playable():
    songs, errors = load_songs(split_songs("train"))
    assert not errors and len(songs) == 150
    assert all(playable(s) for s in songs)
