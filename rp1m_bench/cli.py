"""`rp1m-bench`: a thin command line over the library; each command calls one function."""

from __future__ import annotations

import argparse
import json
import sys
import warnings
from pathlib import Path

from rp1m_bench import numerics
from rp1m_bench.atomic import write_json
from rp1m_bench.config import parse_overrides
from rp1m_bench.errors import Rp1mError
from rp1m_bench.progress import console as _console
from rp1m_bench.progress import report_errors as _report_errors

# -- songs ------------------------------------------------------------------------------------


def _cmd_songs(args) -> int:
    from rp1m_bench.music import song_summaries

    rows, errors = song_summaries(args.split, args.subset, args.songs, args.midi_dir)
    if args.json:
        print(json.dumps({"songs": rows, "errors": errors}, indent=2))
    else:
        from rich.table import Table

        title = f"{args.split} split" + (f", first {args.subset}" if args.subset else "")
        table = Table(title=title if not args.midi_dir else str(args.midi_dir))
        for col in ("#", "song", "duration (s)", "notes", "key range", "max keys"):
            table.add_column(col, justify="right" if col not in ("song", "key range") else "left")
        for i, row in enumerate(rows):
            table.add_row(
                str(i), row["id"], f"{row['duration_s']:.1f}", str(row["notes"]),
                "–".join(row["key_range"]), str(row["max_simultaneous"]),
            )
        _console().print(table)
    _report_errors(errors)
    return 1 if errors else 0


# -- eval -------------------------------------------------------------------------------------


def _cmd_eval(args) -> int:
    from rp1m_bench.env import EnvConfig, parse_fingers
    from rp1m_bench.evaluation import evaluation_report

    config = EnvConfig(disabled_fingers=parse_fingers(args.disable_fingers or ""))
    report = evaluation_report(
        args.actor, args.split, args.subset, args.songs, args.seed, args.workers,
        not args.no_floors, args.midi_dir, config, progress=not args.json, ray_address=args.ray_address,
    )
    if args.out:
        write_json(Path(args.out), report)
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        print_report(report)
    _report_errors(report["errors"])
    return 1 if report["errors"] else 0


def print_report(report: dict) -> None:
    """Prints per-song F1 with the floors beside it, then the means."""
    from rich.table import Table

    actors = [report["actor"]] + list(report.get("floors", {}))
    runs = {report["actor"]: report, **report.get("floors", {})}
    where = report["split"] or "songs"
    table = Table(title=f"key-press F1 on {where} (seed {report['seed']})")
    table.add_column("song")
    for actor in actors:
        table.add_column(f"{actor} F1", justify="right")
    table.add_column("onset F1", justify="right")
    table.add_column("sustain F1", justify="right")
    by_song = {a: {s["song"]: s for s in runs[a]["songs"]} for a in actors}
    for song in [s["song"] for s in report["songs"]]:
        main = by_song[report["actor"]][song]
        cells = [_fmt(by_song[a][song].get("f1")) for a in actors]
        flag = " [yellow](flagged)[/yellow]" if main["flagged"] and "error" not in main else ""
        table.add_row(song + flag, *cells, _fmt(main.get("onset_f1")), _fmt(main.get("sustain_f1")))
    mean = report["mean"]
    table.add_section()
    table.add_row(
        "[bold]mean[/bold]", *[_fmt(runs[a]["mean"].get("f1")) for a in actors],
        _fmt(mean.get("onset_f1")), _fmt(mean.get("sustain_f1")),
    )
    _console().print(table)


def _fmt(value) -> str:
    return "–" if value is None else f"{value:.3f}"


# -- specialists ------------------------------------------------------------------------------


def _cmd_specialist(args) -> int:
    if not (args.song or args.songs):
        raise Rp1mError("specialist train needs --song ID (or --songs ID ...)")
    overrides = parse_overrides(args.set)
    from rp1m_bench.train.specialist import train_specialists

    results = train_specialists(
        args.songs or [args.song], args.steps, args.out, args.reward, args.seed, overrides,
        args.eval_every, args.wandb_mode, args.ray_address,
    )
    print(json.dumps(results, indent=2))
    return 1 if any("error" in r for r in results.values()) else 0


# -- dataset ----------------------------------------------------------------------------------


def _cmd_collect(args) -> int:
    from rp1m_bench.dataset import collect, resolve_songs

    songs = resolve_songs(args.songs)
    result = collect(
        songs, args.rollouts, args.expert, args.root, args.repo_id, args.seed, args.workers,
        args.ray_address, args.midi_dir, progress=not args.json, dart_noise=args.dart_noise,
        transpose=args.transpose, numerics_mode=args.numerics,
    )
    if args.json:
        print(json.dumps(result.to_json(), indent=2))
    else:
        console = _console()
        console.print(
            f"[bold]{result.root}[/bold]: {result.episodes} episodes, {result.frames:,} frames from "
            f"{len(songs) - len(result.errors)} songs ({len(result.collected)} collected now, "
            f"{len(result.reused)} reused) in {result.seconds:.0f} s (merge {result.merge_seconds:.0f} s)"
        )
        if result.episodes:
            from rp1m_bench.dataset import song_summary

            summary = song_summary(result.root, args.repo_id)
            f1 = [s["f1_mean"] for s in summary.values()]
            console.print(f"song F1: mean {sum(f1) / len(f1):.3f}, min {min(f1):.3f}, max {max(f1):.3f}")
    _report_errors(result.errors)
    return 1 if result.errors else 0


def _cmd_dataset(args) -> int:
    from rp1m_bench.dataset import dataset_info

    if args.dataset_command == "info":
        print(json.dumps(dataset_info(args.root, args.repo_id), indent=2))
    elif args.dataset_command == "card":
        from rp1m_bench.dataset.card import write_card

        for path in write_card(args.root, args.repo_id, args.out):
            print(path)
    elif args.dataset_command == "stats":
        from rp1m_bench.dataset.stats import dataset_statistics, plot_statistics

        for path in plot_statistics(dataset_statistics(args.root, args.repo_id), args.out):
            print(path)
    elif args.dataset_command == "push":
        from rp1m_bench.dataset.card import push_dataset

        root = push_dataset(args.root, args.repo_id, args.hub_id, args.private)
        print(f"pushed {root} to https://huggingface.co/datasets/{args.hub_id}")
    return 0


def _cmd_convert(args) -> int:
    from rp1m_bench.dataset.convert import convert_zarr

    result = convert_zarr(args.zarr, args.root, args.repo_id, progress=not args.json)
    print(json.dumps(result, indent=2))
    _report_errors(result["errors"])
    return 1 if result["errors"] else 0


# -- train ------------------------------------------------------------------------------------


def _cmd_train(args) -> int:
    from rp1m_bench.train import TrainSettings, train

    overrides = parse_overrides(args.set)
    settings = TrainSettings(
        policy=args.policy, songs=args.songs, steps=args.steps, seed=args.seed,
        out=args.out or Path(f"runs/{args.policy}-{args.songs}-s{args.seed}"), root=args.root,
        repo_id=args.repo_id, min_f1=args.min_f1, overrides=overrides, batch_size=args.batch_size,
        eval_every=args.eval_every, eval_songs=args.eval_songs, eval_workers=args.workers,
        wandb_mode=args.wandb_mode, device=args.device, precision=args.precision,
        progress=not args.json,
    )
    result = train(settings)
    if not result.main:  # another process of a data-parallel run: the first one reports
        return 0
    evals = [h for h in result.history if "eval_f1" in h]
    summary = {"out": str(result.out), "step": result.step, "resumed_from": result.resumed_from,
               "samples_per_second": round(result.samples_per_second, 1),
               "loss": next((h["loss"] for h in reversed(result.history) if "loss" in h), None),
               "eval": evals[-1] if evals else None}
    print(json.dumps(summary, indent=2))
    return 0


def _cmd_dagger(args) -> int:
    from rp1m_bench.train import DaggerSettings, run_dagger

    settings = DaggerSettings(
        policy=args.policy, songs=args.songs, rounds=args.rounds, root=args.root,
        out=args.out or Path(f"runs/dagger-{args.policy}-{args.songs}-s{args.seed}"), beta=args.beta,
        beta_decay=args.beta_decay, rollouts=args.rollouts, expert=args.expert_spec, steps=args.steps,
        steps_per_round=args.steps_per_round, seed=args.seed, batch_size=args.batch_size,
        overrides=parse_overrides(args.set), workers=args.workers, progress=not args.json,
    )
    report = run_dagger(settings)
    print(json.dumps(report["rounds"], indent=2))
    return 0


# -- benchmark --------------------------------------------------------------------------------


def _cmd_benchmark(args) -> int:
    from rp1m_bench.benchmark import GridSettings, load_budgets, run_grid

    settings = GridSettings(
        policies=[] if args.table_only else args.policies, songs=args.songs, steps=args.steps, seeds=args.seeds,
        root=args.root, runs=args.runs, results=args.results, batch_size=args.batch_size,
        diffusion_inference=args.diffusion_inference,
        workers=args.workers, overrides=parse_overrides(args.set),
        collect=not (args.no_collect or args.table_only), rollouts=args.rollouts,
        budgets=load_budgets(args.budgets) if args.budgets else {},
    )
    out = run_grid(settings)
    print((args.results / "table.md").read_text())
    print(json.dumps({"table": str(args.results / "table.json"), "plot": str(args.results / "f1_vs_songs.png"),
                      "cells": len([r for r in out["rows"] if r["songs"]]) // 2}, indent=2))
    return 0


# -- leaderboard ------------------------------------------------------------------------------


def _cmd_leaderboard(args) -> int:
    from rp1m_bench import leaderboard

    if args.leaderboard_command == "submit":
        data = leaderboard.make_submission(args.checkpoint, args.method, args.inference, args.workers, progress=True)
        out = args.out or Path("leaderboard/submissions") / f"{Path(args.checkpoint).name}.json"
        write_json(out, data)
        print(json.dumps({"submission": str(out), "id_f1": data["results"]["in_distribution"]["f1"],
                          "ood_f1": data["results"]["out_of_distribution"]["f1"]}, indent=2))
    elif args.leaderboard_command == "verify":
        try:
            measured = leaderboard.verify(args.submission, args.checkpoint, args.workers, records=args.records)
        except leaderboard.VerificationError as exc:
            _console(stderr=True).print(f"[red]rejected:[/red] {exc}", highlight=False, soft_wrap=True)
            return 1
        print(json.dumps({"verified": str(args.submission),
                          **{k: v["f1"] for k, v in measured.items()}}, indent=2))
    elif args.leaderboard_command == "import":
        try:
            paths = leaderboard.import_grid(args.results, args.dir, args.tag)
        except leaderboard.VerificationError as exc:
            _console(stderr=True).print(f"[red]refused:[/red] {exc}", highlight=False, soft_wrap=True)
            return 1
        for path in [*paths, *leaderboard.render(args.dir)]:
            print(path)
    else:
        for path in leaderboard.render(args.dir):
            print(path)
    return 0


# -- render -----------------------------------------------------------------------------------


def _cmd_render(args) -> int:
    import os

    if not os.environ.get("MUJOCO_GL") and not os.environ.get("DISPLAY"):
        os.environ["MUJOCO_GL"] = "egl"  # before mujoco is imported: offscreen, no display needed
    from rp1m_bench.render import render

    summary = render(args.song, args.actor, args.out, args.seed, not args.no_video, args.width, args.height,
                     args.camera, args.max_steps, args.midi_dir)
    for problem in summary["problems"]:
        _console(stderr=True).print(f"[yellow]warning:[/yellow] {problem}", highlight=False, soft_wrap=True)
    print(json.dumps({"files": summary["files"], "f1": summary["metrics"]["f1"], "problems": summary["problems"]},
                     indent=2))
    return 0


# -- demo -------------------------------------------------------------------------------------


def _cmd_demo(args) -> int:
    from rp1m_bench.demo import run_demo

    report = run_demo(args.out, args.policy, args.steps, args.rollouts, args.workers)
    return 1 if report["collected"]["errors"] else 0


# -- parser -----------------------------------------------------------------------------------


def _song_args(p) -> None:
    p.add_argument("--split", choices=("train", "id", "ood"), default=None)
    p.add_argument("--subset", type=int, default=None, help="first N songs of the train pool")
    p.add_argument("--songs", nargs="+", default=None, metavar="ID", help="song ids instead of a split")
    p.add_argument("--midi-dir", type=Path, default=None, help="a folder of your MIDI/MusicXML files")
    p.add_argument("--json", action="store_true", help="print JSON")


def _add_songs(sub) -> None:
    p = sub.add_parser("songs", help="list a split's songs with duration, notes and key range")
    _song_args(p)
    p.set_defaults(func=_cmd_songs, default_split="train")


def _add_eval(sub) -> None:
    p = sub.add_parser("eval", help="score an actor with the shared evaluator")
    p.add_argument("--actor", required=True,
                   help="none, random, expert[:noise=0.01,search=gated|every,budget=8,cache=disk|memory|off], "
                        "specialist:DIR, policy:DIR, lerobot:DIR")
    _song_args(p)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--workers", type=int, default=None, help="processes (default: all cores)")
    p.add_argument("--no-floors", action="store_true", help="skip the none/random floor actors")
    p.add_argument("--disable-fingers", default=None, help="e.g. rh_little,lh_little")
    p.add_argument("--out", type=Path, default=None, help="also write the JSON report here")
    p.add_argument("--ray-address", default=None, help="Ray cluster ('auto', an address, or 'local')")
    p.set_defaults(func=_cmd_eval, default_split="id")


def _add_specialist(sub) -> None:
    p = sub.add_parser("specialist", help="OT-DroQ specialists (the paper's per-song RL experts)")
    spec = p.add_subparsers(dest="specialist_command", required=True)
    p = spec.add_parser("train", help="train (or resume) a specialist on a song")
    p.add_argument("--song", default=None)
    p.add_argument("--songs", nargs="+", default=None, help="several songs: one specialist each")
    p.add_argument("--steps", type=int, required=True)
    p.add_argument("--out", type=Path, default=Path("runs/specialist"))
    p.add_argument("--reward", choices=("ot", "human", "none"), default="ot", help="fingering reward")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--eval-every", type=int, default=10_000)
    p.add_argument("--set", nargs="*", metavar="KEY=VALUE", help="override configs/droq.yaml")
    p.add_argument("--wandb-mode", choices=("offline", "online", "disabled"), default="offline")
    p.add_argument("--ray-address", default=None, help="Ray cluster ('auto', an address, or 'local')")
    p.set_defaults(func=_cmd_specialist)


def _add_collect(sub) -> None:
    p = sub.add_parser("collect", help="roll an expert out on songs into the RP1M LeRobotDataset")
    p.add_argument("--songs", nargs="+", default=["12"],
                   help="a nested subset size (12 25 50 100 150), 'all', or song ids (default 12)")
    p.add_argument("--rollouts", type=int, default=2, help="episodes per song (different seeds)")
    p.add_argument("--dart-noise", type=float, default=0.0, metavar="F",
                   help="DART: execute the expert's action plus N(0, F × range) noise and record the clean "
                        "action as `action` (the executed one as `executed_action`); the default expert "
                        "is then `expert`, with no noise of its own")
    p.add_argument("--transpose", type=int, default=0, metavar="N",
                   help="rollouts after a song's first play it shifted by up to ±N semitones, where it "
                        "stays on the 88 keys (per-episode metadata rp1m/transpose)")
    p.add_argument("--expert", default=None, help="actor spec (default expert:noise=0.01, or expert under "
                   "--dart-noise; or specialist:DIR)")
    p.add_argument("--root", type=Path, default=None, help="dataset folder (default $HF_LEROBOT_HOME/rp1m)")
    p.add_argument("--repo-id", default="rp1m")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--workers", type=int, default=None, help="processes (default: all cores)")
    p.add_argument("--ray-address", default=None, help="Ray cluster ('auto', an address, or 'local')")
    p.add_argument("--midi-dir", type=Path, default=None)
    p.add_argument("--numerics", choices=numerics.MODES, default="portable",
                   help="portable (default): the expert computes with OpenBLAS's and numpy's AVX2 paths on any "
                        "x86-64 CPU with AVX2 and FMA, so CPUs with and without AVX-512 collect the same data; "
                        "native: the CPU's own (AVX-512 where it has it)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_cmd_collect)


def _add_dataset(sub) -> None:
    p = sub.add_parser("dataset", help="inspect, describe and publish the dataset")
    ds = p.add_subparsers(dest="dataset_command", required=True)
    for name, text in (("info", "counts and the collection request"), ("card", "write the dataset card"),
                       ("stats", "draw the paper's Figure 4 from the data"), ("push", "upload to the Hub")):
        q = ds.add_parser(name, help=text)
        q.add_argument("--root", type=Path, default=None)
        q.add_argument("--repo-id", default="rp1m")
        if name == "card":
            q.add_argument("--out", type=Path, default=None, help="also write the card here")
        if name == "stats":
            q.add_argument("--out", type=Path, default=Path("dataset_cards/rp1m/figures"))
        if name == "push":
            q.add_argument("--hub-id", required=True, help="USER/NAME on the Hub")
            q.add_argument("--private", action="store_true")
        q.set_defaults(func=_cmd_dataset)


def _add_convert(sub) -> None:
    p = sub.add_parser("convert", help="convert the RP1M authors' zarr layout into the LeRobot features")
    p.add_argument("--zarr", type=Path, required=True)
    p.add_argument("--root", type=Path, default=None)
    p.add_argument("--repo-id", default="rp1m")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_cmd_convert)


def _add_train(sub) -> None:
    p = sub.add_parser("train", help="train an imitation policy on the first N songs of the dataset")
    p.add_argument("--policy", required=True, help="bc-mlp, bet, dp-u or dp-t")
    p.add_argument("--songs", type=int, default=12, help="nested subset size: 12 25 50 100 150")
    p.add_argument("--steps", type=int, default=1000)
    p.add_argument("--batch-size", type=int, default=None)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=Path, default=None, help="run folder (default runs/<policy>-<songs>-s<seed>)")
    p.add_argument("--root", type=Path, default=None, help="dataset folder (default $HF_LEROBOT_HOME/rp1m)")
    p.add_argument("--repo-id", default="rp1m")
    p.add_argument("--min-f1", type=float, default=0.0, help="train only on episodes with F1 ≥ this")
    p.add_argument("--set", nargs="*", metavar="KEY=VALUE", help="override configs/policies/<policy>.yaml")
    p.add_argument("--eval-every", type=int, default=0, help="evaluate every N steps (0: at the end)")
    p.add_argument("--eval-songs", type=int, default=3, help="first N in-distribution songs to evaluate on")
    p.add_argument("--workers", type=int, default=None, help="evaluation processes")
    p.add_argument("--wandb-mode", choices=("offline", "online", "disabled"), default="offline")
    p.add_argument("--device", default="auto", help="auto, cpu or cuda")
    p.add_argument("--precision", default="auto", choices=["auto", "fp32", "bf16"],
                   help="bf16: matmuls in bfloat16 (autocast); auto picks it on AMX CPUs and CUDA")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_cmd_train)


def _add_dagger(sub) -> None:
    p = sub.add_parser("dagger", help="DAgger: the policy plays, the training-free expert labels, training continues")
    p.add_argument("--policy", required=True, help="bc-mlp, bet, dp-u or dp-t")
    p.add_argument("--songs", type=int, default=12, help="nested subset size: 12 25 50 100 150")
    p.add_argument("--rounds", type=int, default=4, help="rounds after round 0 (training on the offline data)")
    p.add_argument("--beta", type=float, default=0.5, help="round 1's share of steps the expert executes")
    p.add_argument("--beta-decay", type=float, default=0.5, help="β of round r = beta × decay^(r-1)")
    p.add_argument("--rollouts", type=int, default=1, help="labelled episodes per song per round")
    p.add_argument("--expert", dest="expert_spec", default="expert", help="the labelling expert's spec")
    p.add_argument("--steps", type=int, default=1000, help="training steps of round 0")
    p.add_argument("--steps-per-round", type=int, default=1000)
    p.add_argument("--batch-size", type=int, default=None)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--root", type=Path, default=None, help="the offline dataset (default $HF_LEROBOT_HOME/rp1m)")
    p.add_argument("--out", type=Path, default=None, help="run folder (default runs/dagger-<policy>-<songs>-s<seed>)")
    p.add_argument("--set", nargs="*", metavar="KEY=VALUE", help="override configs/policies/<policy>.yaml")
    p.add_argument("--workers", type=int, default=None)
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_cmd_dagger)


def _add_benchmark(sub) -> None:
    p = sub.add_parser("benchmark", help="the multi-task table: train and score policies × song counts")
    p.add_argument("--policies", nargs="+", default=["bc-mlp", "bet", "dp-u", "dp-t"])
    p.add_argument("--songs", nargs="+", type=int, default=[12, 25, 50, 100, 150])
    p.add_argument("--steps", type=int, default=2000)
    p.add_argument("--seeds", nargs="+", type=int, default=[0])
    p.add_argument("--batch-size", type=int, default=None)
    p.add_argument("--diffusion-inference", default="ddim-10", help="ddim-N (fast) or ddpm (the paper's)")
    p.add_argument("--root", type=Path, default=None)
    p.add_argument("--runs", type=Path, default=Path("runs/benchmark"))
    p.add_argument("--results", type=Path, default=Path("benchmarks/results/grid"))
    p.add_argument("--workers", type=int, default=None)
    p.add_argument("--set", nargs="*", metavar="KEY=VALUE", help="config overrides for every policy of this run")
    p.add_argument("--budgets", type=Path, default=None, metavar="YAML",
                   help="per-policy steps / batch_size / seeds / overrides over the flags above "
                        "(configs/grid_cpu.yaml: the committed table's)")
    p.add_argument("--rollouts", type=int, default=2, help="rollouts per song when songs must be collected first")
    p.add_argument("--no-collect", action="store_true", help="fail instead of collecting songs the dataset lacks")
    p.add_argument("--table-only", action="store_true",
                   help="rewrite the table, plot and leaderboard entries from the finished cells in --results; "
                        "trains nothing (a cell scored under another MuJoCo release is scored again)")
    p.set_defaults(func=_cmd_benchmark)


def _add_leaderboard(sub) -> None:
    p = sub.add_parser("leaderboard", help="submit, verify and render leaderboard entries")
    lb = p.add_subparsers(dest="leaderboard_command", required=True)
    q = lb.add_parser("submit", help="score a checkpoint on both splits and write a submission JSON")
    q.add_argument("checkpoint", type=Path)
    q.add_argument("--method", default=None, help="the name shown on the leaderboard")
    q.add_argument("--inference", default=None, help="diffusion only: ddpm or ddim-N")
    q.add_argument("--workers", type=int, default=None)
    q.add_argument("--out", type=Path, default=None)
    q = lb.add_parser("verify", help="re-score a submission's checkpoint and check every claim")
    q.add_argument("submission", type=Path)
    q.add_argument("--checkpoint", type=Path, required=True)
    q.add_argument("--workers", type=int, default=None)
    q.add_argument("--records", type=Path, default=None, metavar="DIR",
                   help="write the verification record there (leaderboard/verified: what the page shows)")
    q = lb.add_parser("import", help="copy a grid's submissions and their records onto the board, then render it")
    q.add_argument("results", type=Path, help="a grid's results folder (benchmark --results)")
    q.add_argument("--tag", default=None, help="the recipe's name in the board's file names, e.g. dart-k8 (default: none)")
    q.add_argument("--dir", type=Path, default=Path("leaderboard"))
    q = lb.add_parser("render", help="build leaderboard/README.md and leaderboard/index.html")
    q.add_argument("--dir", type=Path, default=Path("leaderboard"))
    p.set_defaults(func=_cmd_leaderboard)


def _add_render(sub) -> None:
    p = sub.add_parser("render", help="video with sound, piano roll and fingering of an actor playing a song")
    p.add_argument("--song", required=True)
    p.add_argument("--actor", default="expert", help="any actor spec: expert, policy:DIR, specialist:DIR, lerobot:DIR, ...")
    p.add_argument("--out", type=Path, default=Path("runs/render"))
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--no-video", action="store_true", help="only the figures")
    p.add_argument("--width", type=int, default=640)
    p.add_argument("--height", type=int, default=360)
    p.add_argument("--camera", default="piano/back", help="a camera of the scene (piano/back, piano/topdown, ...)")
    p.add_argument("--max-steps", type=int, default=None, help="stop after N control steps")
    p.add_argument("--midi-dir", type=Path, default=None)
    p.set_defaults(func=_cmd_render)


def _add_demo(sub) -> None:
    p = sub.add_parser("demo", help="the whole pipeline on a small embedded default (collect → train → leaderboard)")
    p.add_argument("--out", type=Path, default=Path("runs/demo"))
    p.add_argument("--policy", default="bc-mlp")
    p.add_argument("--steps", type=int, default=1500)
    p.add_argument("--rollouts", type=int, default=1)
    p.add_argument("--workers", type=int, default=None)
    p.set_defaults(func=_cmd_demo)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="rp1m-bench", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    for add in (_add_songs, _add_eval, _add_specialist, _add_collect, _add_dataset, _add_convert, _add_train, _add_dagger, _add_benchmark, _add_leaderboard, _add_render, _add_demo):
        add(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    warnings.filterwarnings("ignore", category=DeprecationWarning)
    warnings.filterwarnings("ignore", message=".*ffmpeg.*")
    args = build_parser().parse_args(argv)
    if getattr(args, "split", "x") is None:
        args.split = args.default_split
    try:
        return args.func(args)
    except (Rp1mError, ValueError, KeyError) as exc:
        _console(stderr=True).print(f"[red]error:[/red] {exc}", highlight=False, soft_wrap=True)
        return 2


if __name__ == "__main__":
    sys.exit(main())
