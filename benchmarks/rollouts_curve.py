"""F1 against DART rollouts per song, at 12 and at 150 songs, from the data-recipe records.

    .venv/bin/python benchmarks/rollouts_curve.py

Reads the `dart-k*` arms (DART 0.05, untransposed) of benchmarks/results/data_recipe_*.json — each
arm is BC-MLP trained on one collection, scored at the evaluation seed on both splits — and writes
benchmarks/results/rollouts_curve.json (the points, each with its record, commit, CPU and training
steps) and rollouts_curve.png. Runs nothing: the numbers are the records'.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from record import REPO, provenance  # noqa: E402

RESULTS = REPO / "benchmarks" / "results"


def points() -> list[dict]:
    """Returns one point per DART arm of every data-recipe record, sorted by songs and rollouts."""
    out = []
    for path in sorted(RESULTS.glob("data_recipe_*.json")):
        record = json.loads(path.read_text())
        songs = record["settings"]["songs"]
        for arm in record["arms"].values():
            if not (arm["arm"].startswith("dart-k") and arm["transpose"] == 0 and arm["dart_noise"] > 0):
                continue
            out.append({"songs": songs, "rollouts_per_song": arm["rollouts_per_song"], "steps": arm["train"]["steps"],
                        "episodes": arm["dataset"]["episodes"], "id_f1": arm["id_f1"], "ood_f1": arm["ood_f1"],
                        "seed": record["settings"].get("seed", 0), "record": path.name, "commit": record.get("commit"), "cpu": record["machine"]["cpu"]})
    return sorted(out, key=lambda p: (p["songs"], p["rollouts_per_song"], p["steps"]))


def plot(pts: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    fig, ax = plt.subplots(figsize=(7.6, 3.6))
    for songs, marker in ((12, "o"), (150, "s")):
        mine = [p for p in pts if p["songs"] == songs]
        steps = sorted({p["steps"] for p in mine})
        for key, colour, label in (("id_f1", "C0", "in-distribution"), ("ood_f1", "C1", "out-of-distribution")):
            for s in steps:
                ks = sorted({p["rollouts_per_song"] for p in mine if p["steps"] == s})
                seeds = [[p[key] for p in mine if p["steps"] == s and p["rollouts_per_song"] == k] for k in ks]
                # seeds of one recipe are one point: their mean, with their range as the error bar
                ax.errorbar(ks, [np.mean(v) for v in seeds], yerr=[[np.mean(v) - min(v) for v in seeds],
                                                                   [max(v) - np.mean(v) for v in seeds]],
                            marker=marker, color=colour, capsize=3, fillstyle="full" if s == min(steps) else "none",
                            linestyle="-" if songs == 12 else "--", label=f"{songs} songs, {label}, {s // 1000}k steps")
    ax.set_xscale("log", base=2)
    ax.set(xlabel="DART rollouts per song", ylabel="key-press F1", title="BC-MLP: rollouts per song")
    ax.grid(alpha=0.3)
    ax.legend(frameon=False, fontsize=7, loc="center left", bbox_to_anchor=(1.0, 0.5))
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main() -> None:
    pts = points()
    out = RESULTS / "rollouts_curve.json"
    out.write_text(json.dumps({"points": pts, **provenance()}, indent=1) + "\n")
    plot(pts, out.with_suffix(".png"))
    for p in pts:
        print(f"{p['songs']:4d} songs  K={p['rollouts_per_song']:<3d} {p['steps']:6d} steps  seed {p['seed']}  ID {p['id_f1']:.3f}  "
              f"OOD {p['ood_f1']:.3f}  ({p['record']}, {p['cpu']})")


if __name__ == "__main__":
    main()
