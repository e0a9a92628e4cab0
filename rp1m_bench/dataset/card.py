"""The dataset card (the Hub README), generated from the data with lerobot's card template, and
publishing a collection with it on the Hub."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rp1m_bench.atomic import write_text
from rp1m_bench.dataset import features as F
from rp1m_bench.dataset.load import collection_info, dataset_root, episodes_table
from rp1m_bench.music.splits import split_songs, subsets

CITATION = """@inproceedings{zhao2024rp1m,
  title     = {{RP1M}: A Large-Scale Motion Dataset for Piano Playing with Bi-Manual Dexterous Robot Hands},
  author    = {Zhao, Yi and Chen, Le and Schneider, Jan and Gao, Quankai and Kannala, Juho and
               Sch{\\"o}lkopf, Bernhard and Pajarinen, Joni and B{\\"u}chler, Dieter},
  booktitle = {Proceedings of The 8th Conference on Robot Learning (CoRL 2024)},
  series    = {PMLR}, volume = {270}, pages = {5184--5203}, year = {2025}
}
@inproceedings{zakka2023robopianist,
  title     = {{RoboPianist}: Dexterous Piano Playing with Deep Reinforcement Learning},
  author    = {Zakka, Kevin and Wu, Philipp and Smith, Laura and Gileadi, Nimrod and Howell, Taylor and
               Peng, Xue Bin and Singh, Sumeet and Tassa, Yuval and Florence, Pete and Zeng, Andy and
               Abbeel, Pieter},
  booktitle = {Conference on Robot Learning (CoRL)},
  year      = {2023}
}"""

SOURCE_LICENSES = {
    "music21": "scores from the music21 corpus (music21 is BSD-3-Clause; the corpus scores are public-domain "
               "works, see music21's corpus documentation for each file's provenance)",
    "robopianist": "MIDI files shipped with robopianist 1.0.10 (Apache-2.0)",
    "midi": "users' own MIDI/MusicXML files: the user's licence applies",
    "file": "users' own MIDI/MusicXML files: the user's licence applies",
}

FEATURE_DOCS = {
    "observation.state": "hand joint angles (2×23, right then left) and fingertip positions (2×15, metres)",
    "observation.environment_state": "piano key states (88, 0–1), sustain pedal (1), goal: keys and sustain "
                                     "due at this and the next 10 steps (11×89)",
    "action": "joint position targets, 19 per hand (RoboPianist's reduced action space), then sustain: "
              "the expert's action for this state (with DART, its clean action, not the executed one)",
    "executed_action": "what the environment received: `action`, plus DART's noise when the collection used it",
    "fingering": "key (0–87) the OT reward assigned to each finger this step, or -1: the discovered fingering",
    "next.reward": "the RP1M reward of this step (OT + key press + sustain + collision + energy)",
    "next.done": "true on the episode's last frame",
}


def _source(song_id: str) -> str:
    return song_id.split(":", 1)[0] if ":" in song_id else "file"


def card_text(root: Path | None = None, repo_id: str = F.REPO_ID) -> str:
    """Returns the card's description: features, songs, counts, F1 statistics, expert, licences."""
    root = dataset_root(root, repo_id)
    table = episodes_table(root, repo_id)
    info = collection_info(root, repo_id)
    request = info.get("request", {})
    settings = info.get("settings", {})
    songs = list(dict.fromkeys(table["song_id"]))
    pool = split_songs("train")
    ood = set(split_songs("ood"))
    frames = int(table["length"].sum())
    f1 = table["f1"].to_numpy()
    lines = [
        "RP1M-style motion data for bimanual robot piano playing: two simulated Shadow hands (MuJoCo, "
        "the RoboPianist models) play sheet music; each episode is one song (a chunk of at most 550 "
        "control steps of a piece), played by an expert. Made with rp1m-bench's "
        "`rp1m-bench collect`; load it with "
        f"`LeRobotDataset(\"{repo_id}\")`.",
        "",
        "## Counts",
        "",
        f"- **{len(table)} episodes**, **{frames:,} frames** ({frames / F.FPS / 3600:.2f} h at {F.FPS} Hz), "
        f"**{len(songs)} songs** from {table['piece'].nunique()} pieces",
        f"- episode F1: mean {f1.mean():.3f}, median {np.median(f1):.3f}, "
        f"{(f1 >= 0.75).mean():.0%} ≥ 0.75, {(f1 >= 0.5).mean():.0%} ≥ 0.5",
        "",
        "## Expert and settings",
        "",
        f"- expert: `{request.get('expert', '?')}`, **{request.get('rollouts', '?')} rollouts per song**, "
        f"seed {request.get('seed', '?')}",
        (f"- DART: the executed action is the expert's plus Gaussian noise of {request['dart_noise']} × each "
         "actuator's range; `action` is the expert's clean action, `executed_action` what was executed"
         if request.get("dart_noise") else
         "- no DART noise: `action` is what was executed (any noise in the expert spec is in the labels)"),
        (f"- transposition: rollouts after a song's first play it shifted by up to ±{request['transpose']} "
         "semitones (per-episode `rp1m/transpose`)" if request.get("transpose") else "- no transposition"),
        *([(f"- numerics: the expert computed with `{', '.join(sorted(set(table['numerics'].fillna('')) - {''}))}` "
            f"(`--numerics {request.get('numerics', 'native')}`; per-episode `rp1m/numerics`): the same "
            "song, seed and code give the same data wherever those are the paths")]
          if "numerics" in table and set(table["numerics"].fillna("")) - {""} else []),
        "- control step 0.05 s (physics 0.005 s), tempo stretch 1.25, silence trimmed, gravity compensation, "
        "goal lookahead 10, episodes chunked at 550 steps" if settings else "- settings: see meta/rp1m_collection.json",
        "",
        "## Features",
        "",
        "| feature | dtype | shape | meaning |",
        "|---|---|---|---|",
    ]
    for name, spec in F.feature_spec().items():
        lines.append(f"| `{name}` | {spec['dtype']} | {tuple(spec['shape'])} | {FEATURE_DOCS[name]} |")
    lines += [
        "",
        "`observation.state` followed by `observation.environment_state` and reordered by "
        "`rp1m_bench.dataset.to_observation` is the environment's 1144-dim observation. Per-dimension names "
        "are in `meta/info.json`. The episode's task is its song id, so tasks index songs.",
        "",
        "Per-episode columns in `meta/episodes` (`LeRobotDataset.meta.episodes`): "
        + ", ".join(f"`{c}`" for c in F.EPISODE_COLUMNS)
        + ". Filter by quality, for example `rp1m_bench.dataset.episodes_above(0.75)`.",
        "",
        "## Splits",
        "",
        f"Songs are in rp1m-bench's nested training pool (subsets {', '.join(map(str, subsets()))}); "
        "in-distribution evaluation uses the first 12, and out-of-distribution evaluation uses 20 songs "
        "that no training subset contains.",
        "",
        "| # | song | in pool subset | episodes | F1 mean | F1 min | F1 max |",
        "|---|---|---|---|---|---|---|",
    ]
    for i, song in enumerate(songs):
        rows = table[table["song_id"] == song]
        where = next((f"≤{n}" for n in subsets() if song in pool[:n]), "OOD" if song in ood else "—")
        lines.append(
            f"| {i} | `{song}` | {where} | {len(rows)} | {rows['f1'].mean():.3f} | {rows['f1'].min():.3f} "
            f"| {rows['f1'].max():.3f} |"
        )
    sources = sorted({_source(s) for s in songs})
    lines += ["", "## Licences of the music", ""]
    lines += [f"- `{s}:` {SOURCE_LICENSES.get(s, 'unknown source')}" for s in sources]
    lines += [
        "- the robot and piano models: robopianist's (Apache-2.0), Shadow hand from MuJoCo Menagerie "
        "(Apache-2.0)",
    ]
    return "\n".join(lines)


def make_card(root: Path | None = None, repo_id: str = F.REPO_ID):
    """Returns the huggingface_hub DatasetCard built with lerobot's template."""
    import json

    from lerobot.datasets.utils import create_lerobot_dataset_card

    root = dataset_root(root, repo_id)
    info = json.loads((root / "meta" / "info.json").read_text())
    return create_lerobot_dataset_card(
        tags=["rp1m", "piano", "dexterous-manipulation", "bimanual", "shadow-hand", "mujoco"],
        dataset_info=info, license="other", dataset_description=card_text(root, repo_id),
        url="https://rp1m.github.io",
        paper="https://arxiv.org/abs/2408.11048", citation_bibtex=CITATION, repo_id=repo_id,
    )


def write_card(root: Path | None = None, repo_id: str = F.REPO_ID, out: Path | None = None) -> list[Path]:
    """Writes the card into the dataset (README.md) and, when given, to `out`; returns the paths."""
    root = dataset_root(root, repo_id)
    text = str(make_card(root, repo_id))
    paths = [root / "README.md"] + ([Path(out)] if out else [])
    for path in paths:
        write_text(path, text)
    return paths


def push_dataset(root: Path | None, repo_id: str, hub_id: str, private: bool = False) -> Path:
    """Writes the card and pushes the collection at `root` to the Hub as `hub_id` (lerobot's
    `push_to_hub`); returns the dataset's folder."""
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    root = dataset_root(root, repo_id)
    write_card(root, repo_id)
    LeRobotDataset(hub_id, root=root).push_to_hub(
        tags=["rp1m", "piano"], license="other", private=private,
        dataset_description=card_text(root, repo_id), citation_bibtex=CITATION)
    return root
