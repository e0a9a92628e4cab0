"""DAgger with the training-free expert against the same expert time spent on offline rollouts,
BC-MLP at 12 songs.

    .venv/bin/python benchmarks/dagger_vs_offline.py --recipe-runs runs/data_recipe

Both start from the data recipe's `dart-k4` arm (48 DART episodes, BC-MLP trained 10k steps;
benchmarks/data_recipe.py). DAgger: rounds 1-4, one labelled episode per song per round (48 more
expert episodes), β = 0.5 halving per round, 2,500 training steps per round (20k in all). Offline:
`dart-k8` (96 DART episodes: the same 48 + 48 more expert episodes), 20k steps. Writes
benchmarks/results/dagger_vs_offline_12.json and .png (per-round DAgger F1 beside the offline
arm's). The expert's CPU time per arm is measured from the collections' shard marks.
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from record import REPO, expert_cpu_seconds, provenance  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--recipe-runs", type=Path, default=REPO / "runs" / "data_recipe")
    parser.add_argument("--out", type=Path, default=REPO / "runs" / "dagger12")
    parser.add_argument("--result", type=Path, default=REPO / "benchmarks" / "results" / "dagger_vs_offline_12.json")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    from rp1m_bench.train import DaggerSettings, run_dagger

    base = args.recipe_runs / "dart-k4"
    if not (args.out / "policy").exists():  # round 0 is the recipe's dart-k4 run: same data, config, seed, steps
        shutil.copytree(base / "bc-mlp-s0", args.out / "policy")
    settings = DaggerSettings(policy="bc-mlp", songs=12, rounds=4, root=base / "rp1m", out=args.out, beta=0.5,
                              beta_decay=0.5, rollouts=1, expert="expert", steps=10_000, steps_per_round=2500,
                              workers=args.workers, progress=False)
    report = run_dagger(settings)
    subprocess.run([sys.executable, str(REPO / "benchmarks" / "data_recipe.py"), "--arms", "dart-k8", "--steps",
                    "20000", "--runs", str(args.recipe_runs), "--out", str(args.result.with_name("data_recipe_k8_20k.json")),
                    "--workers", str(args.workers)], check=True)
    offline = json.loads(args.result.with_name("data_recipe_k8_20k.json").read_text())["arms"]["dart-k8"]
    dagger_cpu = expert_cpu_seconds(base / "rp1m") + sum(
        expert_cpu_seconds(args.out / f"round-{r}" / "rp1m") for r in range(1, settings.rounds + 1))
    out = {"dagger": {"rounds": report["rounds"], "expert_episodes": 48 + 12 * settings.rounds,
                      "expert_cpu_s": round(dagger_cpu, 1)},
           "offline": {"arm": "dart-k8", "expert_episodes": 96, "steps": offline["train"]["steps"],
                       "id_f1": offline["id_f1"], "ood_f1": offline["ood_f1"],
                       "expert_cpu_s": round(expert_cpu_seconds(args.recipe_runs / "dart-k8" / "rp1m"), 1)},
           "settings": {k: str(v) if isinstance(v, Path) else v for k, v in settings.__dict__.items()},
           **provenance()}
    args.result.write_text(json.dumps(out, indent=1) + "\n")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.5, 3.4))
    rounds = report["rounds"]
    for key, label, colour in (("id_f1", "in-distribution", "C0"), ("ood_f1", "out-of-distribution", "C1")):
        ax.plot([r["step"] for r in rounds], [r[key] for r in rounds], marker="o", color=colour, label=f"DAgger {label}")
        ax.axhline(offline[key], color=colour, linestyle="--", linewidth=1, label=f"offline dart-k8 {label}")
    ax.set(xlabel="training steps (DAgger round every 2,500)", ylabel="key-press F1", title="BC-MLP, 12 songs")
    ax.grid(alpha=0.3)
    ax.legend(frameon=False, fontsize=7)
    fig.tight_layout()
    fig.savefig(args.result.with_suffix(".png"), dpi=120)
    print(json.dumps({"dagger": [(r["round"], r["id_f1"], r["ood_f1"]) for r in rounds],
                      "offline": (offline["id_f1"], offline["ood_f1"])}))


if __name__ == "__main__":
    main()
