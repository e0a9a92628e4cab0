"""The README's main job: the whole pipeline on a small embedded default, with progress shown."""

from __future__ import annotations

from pathlib import Path

from rp1m_bench.benchmark import GridSettings, run_grid
from rp1m_bench.dataset import DEFAULT_EXPERT, collect
from rp1m_bench.leaderboard import import_grid, render
from rp1m_bench.music.splits import split_songs, subsets
from rp1m_bench.progress import console as _console
from rp1m_bench.progress import report_errors as _report_errors


def run_demo(out: Path = Path("runs/demo"), policy: str = "bc-mlp", steps: int = 1500, rollouts: int = 1,
             workers: int | None = None) -> dict:
    """The README's main job on a small embedded default: collect → train → evaluate → table → leaderboard.

    Collects the first nested subset of the pool (12 songs) with the training-free expert into
    `out/rp1m`, trains `policy` for `steps` on it, scores it on the in-distribution and
    out-of-distribution songs beside the none/random floors, and renders the table and leaderboard.
    """
    console = _console()
    console.rule("[bold]rp1m-bench demo: collect → train → evaluate → leaderboard")
    for split in ("train", "id", "ood"):
        ids = split_songs(split)
        console.print(f"[bold]{split}[/bold]: {len(ids)} songs, e.g. {', '.join(ids[:3])}")
    n = subsets()[0]
    console.print(f"nested training subsets: {subsets()}; the demo uses the first {n} songs")
    out = Path(out)
    console.rule(f"1. collect {n} songs × {rollouts} rollout(s) with `{DEFAULT_EXPERT}`")
    collected = collect(split_songs("train", n), rollouts, DEFAULT_EXPERT, root=out / "rp1m", workers=workers)
    console.print(f"{collected.episodes} episodes, {collected.frames:,} frames in {collected.root}")
    _report_errors(collected.errors)
    console.rule(f"2–3. train {policy} for {steps} steps, score it on both splits beside the floors")
    settings = GridSettings(policies=[policy], songs=[n], steps=steps, root=out / "rp1m", runs=out / "runs",
                            results=out / "results", workers=workers)
    table = run_grid(settings)
    console.print((out / "results" / "table.md").read_text(), highlight=False)
    console.rule("4. leaderboard")
    board = out / "leaderboard"
    import_grid(out / "results", board, None)  # the submissions, the records of what the run measured, the floors
    for path in render(board):
        console.print(f"wrote {path}")
    return {"collected": collected.to_json(), "rows": table["rows"], "leaderboard": str(board)}
