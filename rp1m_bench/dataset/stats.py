"""`rp1m-bench dataset stats`: the paper's Figure 4 from the data (pressed keys, active keys, F1)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rp1m_bench.atomic import write_json
from rp1m_bench.dataset import features as F
from rp1m_bench.dataset.frames import read_columns
from rp1m_bench.dataset.load import dataset_root, episodes_table, open_dataset
from rp1m_bench.env.scene import key_down_fraction
from rp1m_bench.music.goals import BLACK_KEYS


def dataset_statistics(root: Path | None = None, repo_id: str = F.REPO_ID) -> dict:
    """Returns per-key press counts, active keys per piece and episode F1, read from the frames.

    A press is a key onset the expert played: the key's state crosses into RoboPianist's pressed
    band (within 0.5° of the bottom) between two frames of an episode.
    """
    root = dataset_root(root, repo_id)
    dataset = open_dataset(root, repo_id)
    cols = read_columns(dataset, ["observation.environment_state", "episode_index"])
    keys = cols["observation.environment_state"][:, :88] >= key_down_fraction()
    episode = np.asarray(cols["episode_index"])
    same = np.r_[False, episode[1:] == episode[:-1]]
    onsets = keys & ~np.r_[np.zeros((1, 88), bool), keys[:-1]] & same[:, None]
    presses = onsets.sum(axis=0)
    table = episodes_table(root, repo_id)
    piece_of_episode = dict(zip(table["episode_index"], table["piece"]))
    pieces = np.array([piece_of_episode[e] for e in episode])
    active = {p: int(keys[pieces == p].any(axis=0).sum()) for p in dict.fromkeys(table["piece"])}
    total = int(presses.sum())
    return {
        "presses_per_key": presses.tolist(),
        "total_presses": total,
        "black_key_share": float(presses[BLACK_KEYS].sum() / total) if total else 0.0,
        "white_key_share": float(presses[~BLACK_KEYS].sum() / total) if total else 0.0,
        "active_keys_per_piece": active,
        "episode_f1": [float(x) for x in table["f1"]],
        "episodes": len(table), "frames": int(len(episode)),
    }


def plot_statistics(stats: dict, out: Path) -> list[Path]:
    """Draws the three panels of the paper's Figure 4 as PNGs in `out`; returns their paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    presses = np.array(stats["presses_per_key"])
    fig, ax = plt.subplots(figsize=(10, 3))
    ax.bar(np.flatnonzero(~BLACK_KEYS), presses[~BLACK_KEYS], color="#d9d9d9", edgecolor="#555", linewidth=0.3,
           label=f"white keys ({stats['white_key_share']:.0%})")
    ax.bar(np.flatnonzero(BLACK_KEYS), presses[BLACK_KEYS], color="#222", label=f"black keys ({stats['black_key_share']:.0%})")
    ax.set(xlabel="key (0 = A0, 87 = C8)", ylabel="presses", title=f"Pressed keys ({stats['total_presses']:,} presses)")
    ax.legend(frameon=False)
    paths.append(out / "pressed_keys.png")
    fig.tight_layout()
    fig.savefig(paths[-1], dpi=120)
    plt.close(fig)
    for name, values, xlabel, title, bins in (
        ("active_keys.png", list(stats["active_keys_per_piece"].values()), "distinct keys pressed per piece",
         f"Active keys per piece ({len(stats['active_keys_per_piece'])} pieces)", 20),
        ("episode_f1.png", stats["episode_f1"], "episode F1", f"Episode F1 ({stats['episodes']} episodes)",
         np.linspace(0, 1, 21)),
    ):
        fig, ax = plt.subplots(figsize=(5, 3))
        ax.hist(values, bins=bins, color="#4c72b0", edgecolor="white")
        ax.set(xlabel=xlabel, ylabel="count", title=title)
        paths.append(out / name)
        fig.tight_layout()
        fig.savefig(paths[-1], dpi=120)
        plt.close(fig)
    write_json(out / "stats.json", stats)
    return [*paths, out / "stats.json"]
