"""Records a finished `rp1m-bench dagger` run: its per-round F1, the expert CPU-seconds each round's
labelling took (from the collection shards' marks) and the run's settings, with provenance.

    .venv/bin/python benchmarks/dagger_record.py runs/dagger150 benchmarks/results/dagger_150_rounds.json \
        --commit <the commit the run's code was at>

Writes the JSON and the rounds' plot beside it (same name, .png).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from record import expert_cpu_seconds, provenance  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", type=Path, help="the dagger run folder (holds dagger.json)")
    parser.add_argument("out", type=Path)
    parser.add_argument("--commit", default=None, help="the commit the run's code was at, when not HEAD")
    args = parser.parse_args()
    state = json.loads((args.run / "dagger.json").read_text())
    rounds = state["rounds"]
    for row in rounds:
        if row["round"] > 0:
            row["expert_cpu_s"] = round(expert_cpu_seconds(args.run / f"round-{row['round']}" / "rp1m"), 1)
    record = {"settings": state["settings"], "rounds": rounds, **provenance()}
    if args.commit:
        record["run_commit"] = args.commit
    args.out.write_text(json.dumps(record, indent=1) + "\n")
    from rp1m_bench.render.figures import plot_dagger
    from rp1m_bench.train.dagger import dagger_title

    plot_dagger(rounds, args.out.with_suffix(".png"), title=dagger_title(state["settings"]))
    print(json.dumps([(r["round"], round(r["id_f1"], 3), round(r["ood_f1"], 3)) for r in rounds]))


if __name__ == "__main__":
    main()
