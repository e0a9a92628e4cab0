"""Figures of a performance: a piano roll (due vs pressed) and the fingering (who struck each note)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rp1m_bench.music.goals import onsets
from rp1m_bench.render.performance import Performance

CORRECT, MISSED, WRONG = (0.2, 0.65, 0.3), (0.62, 0.75, 0.95), (0.85, 0.2, 0.2)
FINGERS = ("thumb", "index", "middle", "ring", "little")


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _key_span(perf: Performance) -> tuple[int, int]:
    used = np.flatnonzero(perf.notes.any(axis=0) | perf.pressed.any(axis=0))
    if not used.size:
        return 30, 58
    return max(0, int(used[0]) - 2), min(87, int(used[-1]) + 2)


def piano_roll(perf: Performance):
    """Returns a matplotlib Figure: keys over time, correct / missed / wrong presses in three colours."""
    plt = _plt()
    lo, hi = _key_span(perf)
    due, down = perf.notes[:, lo:hi + 1].T, perf.pressed[:, lo:hi + 1].T
    image = np.ones(due.shape + (3,))
    image[due & down] = CORRECT
    image[due & ~down] = MISSED
    image[~due & down] = WRONG
    fig, ax = plt.subplots(figsize=(max(6, min(16, perf.duration / 1.5)), 3.2 + (hi - lo) / 25))
    ax.imshow(image, aspect="auto", origin="lower", interpolation="nearest",
              extent=(0, perf.duration, lo - 0.5, hi + 0.5))
    ax.set(xlabel="time (s)", ylabel="key (0 = A0)",
           title=f"{perf.song_id} — {perf.actor}: F1 {perf.metrics.get('f1', float('nan')):.3f}")
    from matplotlib.patches import Patch

    ax.legend(handles=[Patch(color=CORRECT, label="pressed, due"), Patch(color=MISSED, label="due, missed"),
                       Patch(color=WRONG, label="pressed, not due")], loc="upper right", fontsize=8, framealpha=0.9)
    fig.tight_layout()
    return fig


def struck_notes(perf: Performance) -> list[dict]:
    """Returns each due note (key, onset, end) and the finger that struck it (the fingertip nearest
    the key when it first went down during the note), or None when it was never pressed."""
    starts = onsets(perf.notes)
    notes = []
    for t0, key in zip(*np.nonzero(starts)):
        t1 = t0
        while t1 + 1 < len(perf.notes) and perf.notes[t1 + 1, key] and not starts[t1 + 1, key]:
            t1 += 1
        hit = np.flatnonzero(perf.pressed[t0:t1 + 1, key])
        finger = None
        if hit.size:
            t = t0 + int(hit[0])
            distance = np.linalg.norm(perf.fingertips[t, :, :2] - perf.key_positions[key, :2], axis=1)
            finger = int(np.argmin(distance))
        notes.append({"key": int(key), "onset": int(t0), "end": int(t1), "finger": finger})
    return notes


def fingering_figure(perf: Performance):
    """Returns a Figure in the manner of RP1M's Figure 3: each note, coloured by the finger that struck it."""
    plt = _plt()
    notes = struck_notes(perf)
    lo, hi = _key_span(perf)
    colours = [plt.cm.tab10(i) for i in range(10)]  # one distinct colour per finger
    fig, ax = plt.subplots(figsize=(max(8, min(18, perf.duration / 1.2)), 3.2 + (hi - lo) / 25))
    dt = perf.control_timestep
    for n in notes:
        missed = n["finger"] is None
        ax.barh(n["key"], (n["end"] - n["onset"] + 1) * dt, left=n["onset"] * dt, height=0.8,
                color="white" if missed else colours[n["finger"]], edgecolor="black", linewidth=0.3,
                hatch="////" if missed else None)
        if n["finger"] is not None:
            ax.text((n["onset"] + 0.2) * dt, n["key"], str(n["finger"] % 5 + 1), va="center", fontsize=6)
    from matplotlib.patches import Patch

    handles = [Patch(color=colours[i], label=f"{'RH' if i < 5 else 'LH'} {i % 5 + 1} ({FINGERS[i % 5]})") for i in range(10)]
    handles.append(Patch(facecolor="white", edgecolor="black", hatch="////", label="not struck"))
    struck = sum(n["finger"] is not None for n in notes)
    ax.legend(handles=handles, loc="center left", bbox_to_anchor=(1.0, 0.5), fontsize=7, frameon=False,
              title="finger (1 = thumb)", title_fontsize=7)
    ax.set(xlim=(0, perf.duration), ylim=(lo - 0.5, hi + 0.5), xlabel="time (s)", ylabel="key (0 = A0)",
           title=f"{perf.song_id}: who struck each note ({struck}/{len(notes)} struck)")
    fig.tight_layout()
    return fig


def save(fig, path: Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=130)
    _plt().close(fig)
    return path


def plot_f1_vs_songs(series: dict[tuple[str, str], list[tuple[int, float]]], path: Path,
                     floors: dict[tuple[str, str], float] | None = None) -> Path:
    """Draws F1 against training songs, one line per policy, in-distribution and OOD side by side.

    `series` maps (policy, "id" | "ood") to (songs, F1) points; `floors` maps (actor, split) to a level.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(9, 3.4), sharey=True)
    for ax, split, title in ((axes[0], "id", "in-distribution"), (axes[1], "ood", "out-of-distribution")):
        for (policy, s), pts in series.items():
            if s == split and pts:
                pts = sorted(pts)
                ax.plot([p[0] for p in pts], [p[1] for p in pts], marker="o", label=policy)
        for (actor, s), level in (floors or {}).items():
            if s == split:
                ax.axhline(level, linestyle="--", linewidth=1, color="grey" if actor == "none" else "silver",
                           label=f"{actor} floor")
        ax.set(xscale="log", xlabel="training songs", title=title)
        ax.grid(alpha=0.3)
    counts = sorted({p[0] for pts in series.values() for p in pts})
    for ax in axes:  # ticks at the nested subset sizes, not at powers of ten
        ax.minorticks_off()
        ax.set_xticks(counts, [str(n) for n in counts])
    axes[0].set_ylabel("key-press F1")
    axes[1].legend(frameon=False, fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def plot_dagger(rounds: list[dict], path: Path, title: str = "DAgger with the training-free expert") -> Path:
    """Draws in- and out-of-distribution F1 against the DAgger round (β in the tick labels)."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(5, 3.6))
    x = [r["round"] for r in rounds]
    for key, label in (("id_f1", "in-distribution"), ("ood_f1", "out-of-distribution")):
        ax.plot(x, [r.get(key) for r in rounds], marker="o", label=label)
    ax.set_xticks(x, [f"{r['round']}\nβ={r['beta']:.2g}" for r in rounds])
    ax.set(xlabel="DAgger round", ylabel="key-press F1")
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(frameon=False, fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
