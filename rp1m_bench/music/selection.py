"""How the benchmark's songs were chosen; `python -m rp1m_bench.music.selection` rewrites
configs/splits.yaml from music21's corpus and robopianist's pieces, deterministically.

Rule, in short:
- a chunk is *playable* when at MIN_PLAYABLE_SHARE of its sounding steps the keys split into a
  left group and a right group of at most 5 keys each, each spanning at most MAX_HAND_SPAN
  semitones (music written for people has the odd tenth), and it has at least MIN_STEPS steps
  and MIN_NOTES strikes;
- out-of-distribution: the solo piano works of the corpus (Mozart, Joplin, Chopin, C.P.E. Bach,
  Clara Schumann, Schoenberg, Beach). Each piece's playable chunks are ranked by difficulty
  (strikes per second plus how far the hands must travel, in keys per second); the hardest chunk
  of every piece is taken, then the second-hardest chunks, hardest first, then the third, up to
  20. No chunk of these pieces is ever in the training pool;
- training pool: the first playable chunks (at most 2 per piece) of pieces from seven families
  (robopianist's two pieces, Bach chorales, Palestrina, other Renaissance and medieval polyphony,
  fiddle tunes, string quartets and trios, songs with accompaniment), sampled with a fixed seed to
  family quotas, then interleaved family by family so that every prefix (12, 25, 50, 100, 150) is
  a balanced mix. The first song is TwinkleTwinkleRousseau, the one with human fingering.
"""

from __future__ import annotations

import random
from collections import defaultdict
from pathlib import Path

import numpy as np

from rp1m_bench.errors import SongError
from rp1m_bench.music.goals import onsets
from rp1m_bench.music.library import Song, load_piece
from rp1m_bench.music.sources import corpus_pieces

MAX_HAND_SPAN = 14  # semitones one hand may cover at once
MIN_PLAYABLE_SHARE = 0.95
MIN_STEPS = 150
MIN_NOTES = 20
SUBSETS = (12, 25, 50, 100, 150)
N_OOD = 20
SEED = 1144

OOD_PIECES = (
    "music21:mozart/k545/movement1_exposition",
    "music21:joplin/maple_leaf_rag",
    "music21:chopin/mazurka06-2",
    "music21:cpebach/h186",
    "music21:schumann_clara/polonaise_op1n1",
    "music21:schumann_clara/polonaise_op1n2",
    "music21:schumann_clara/polonaise_op1n3",
    "music21:schumann_clara/polonaise_op1n4",
    "music21:schoenberg/opus19/movement2",
    "music21:schoenberg/opus19/movement6",
    "music21:beach/prayer_of_a_tired_child",
)

# family -> (corpus prefixes or piece ids, how many pieces to sample, training quota in songs)
TRAIN_FAMILIES = {
    "robopianist": (["robopianist:TwinkleTwinkleRousseau", "robopianist:NocturneRousseau"], 2, 2),
    "chorale": (["bach/"], 40, 46),
    "palestrina": (["palestrina/"], 25, 22),
    "polyphony": (["monteverdi/", "josquin/", "trecento/"], 25, 20),
    "fiddle": (["ryansMammoth/"], 30, 25),
    "chamber": (["beethoven/", "mozart/k", "haydn/", "corelli/", "schumann_clara/opus17", "schumann_robert/opus41"], 40, 20),
    "song": (
        [
            "music21:schubert/Lindenbaum", "music21:schumann_robert/dichterliebe_no2",
            "music21:johnson_j_r/lift_every_voice", "music21:liliuokalani/aloha_oe",
            "music21:verdi/laDonnaEMobile", "music21:handel/rinaldo/Lascia_chio_pianga",
            "music21:weber/concertino_clarinet", "music21:schumann_robert/opus48no2",
            "music21:webern/webern_dormi_jesu_op_16_no_2", "music21:airdsAirs/",
        ],
        20,
        15,
    ),
}


def step_playable(keys: np.ndarray) -> bool:
    """Returns True when sorted key numbers split into two hands of ≤5 keys within the span."""
    n = len(keys)
    if n > 10:
        return False
    for i in range(max(0, n - 5), min(5, n) + 1):
        left, right = keys[:i], keys[i:]
        if (i == 0 or left[-1] - left[0] <= MAX_HAND_SPAN) and (
            i == n or right[-1] - right[0] <= MAX_HAND_SPAN
        ):
            return True
    return False


def playable_share(song: Song) -> float:
    """Returns the share of sounding steps whose keys fit two hands."""
    sounding = song.notes[song.notes.any(axis=1)]
    rows, counts = np.unique(sounding, axis=0, return_counts=True)
    fits = np.array([step_playable(np.flatnonzero(r)) for r in rows])
    return float(counts[fits].sum() / counts.sum()) if len(counts) else 0.0


def playable(song: Song) -> bool:
    """Returns True when the song is long and dense enough and nearly all of it fits two hands."""
    if song.n_steps < MIN_STEPS or song.n_notes < MIN_NOTES:
        return False
    return playable_share(song) >= MIN_PLAYABLE_SHARE


def difficulty(song: Song) -> float:
    """Returns strikes per second plus hand travel (mean |Δ key centroid| per second)."""
    strikes = onsets(song.notes)
    steps = np.flatnonzero(strikes.any(axis=1))
    centroids = np.array([np.flatnonzero(strikes[t]).mean() for t in steps])
    travel = np.abs(np.diff(centroids)).sum() if len(centroids) > 1 else 0.0
    return float(strikes.sum() / song.duration + travel / song.duration)


def _expand(entries: list[str]) -> list[str]:
    pieces = []
    for entry in entries:
        if ":" in entry and not entry.endswith("/"):
            pieces.append(entry)
        else:
            pieces.extend(corpus_pieces(entry.removeprefix("music21:")))
    return [p for p in pieces if " " not in p and p not in OOD_PIECES]


def _chunks(piece: str, log) -> list[Song]:
    try:
        return load_piece(piece)
    except SongError as exc:
        log(f"skip {exc}")
        return []


def select_ood(log=print) -> list[dict]:
    """Returns the 20 out-of-distribution songs with their difficulty."""
    ranked = {}
    for piece in OOD_PIECES:
        songs = [s for s in _chunks(piece, log) if playable(s)]
        ranked[piece] = sorted(((difficulty(s), s.id) for s in songs), reverse=True)
    picked: list[tuple[float, str]] = []
    for level in range(max(len(r) for r in ranked.values())):
        candidates = sorted((r[level] for r in ranked.values() if len(r) > level), reverse=True)
        picked += candidates[: N_OOD - len(picked)]
    picked.sort(reverse=True)
    return [{"id": song_id, "difficulty": round(d, 2)} for d, song_id in picked[:N_OOD]]


def select_train(log=print) -> list[dict]:
    """Returns the ordered 150-song training pool."""
    rng = random.Random(SEED)
    by_family: dict[str, list[str]] = defaultdict(list)
    for family, (entries, n_pieces, quota) in TRAIN_FAMILIES.items():
        pieces = _expand(entries)
        if family != "robopianist":
            rng.shuffle(pieces)
        for piece in pieces:
            if len(by_family[family]) >= quota:
                break
            if len({s.partition("#")[0] for s in by_family[family]}) >= n_pieces:
                break
            good = [s.id for s in _chunks(piece, log) if playable(s)][:2]
            by_family[family].extend(good[: quota - len(by_family[family])])
        log(f"{family}: {len(by_family[family])} songs")
    order: list[tuple[str, str]] = []
    queues = {f: list(ids) for f, ids in by_family.items()}
    while any(queues.values()):  # interleave families so that every prefix is mixed
        for family in TRAIN_FAMILIES:
            if queues[family]:
                order.append((family, queues[family].pop(0)))
    return [{"id": song_id, "family": family} for family, song_id in order]


def write_splits(path: Path, log=print) -> dict:
    """Writes the split file and returns its content."""
    import yaml

    ood = select_ood(log)
    train = select_train(log)
    if len(train) < SUBSETS[-1] or len(ood) < N_OOD:
        raise RuntimeError(f"selection found {len(train)} training and {len(ood)} OOD songs")
    train = train[: SUBSETS[-1]]
    content = {
        "subsets": list(SUBSETS),
        "train": train,
        "ood": ood,
    }
    header = "".join(f"# {line}\n" if line else "#\n" for line in __doc__.strip().splitlines()) + "# The in-distribution evaluation set is train[:12]; subset N is train[:N].\n"
    path.write_text(header + yaml.safe_dump(content, sort_keys=False, width=100))
    return content


if __name__ == "__main__":
    root = Path(__file__).resolve().parents[2]
    write_splits(root / "configs" / "splits.yaml")
