"""A MuJoCo flag of the scene, on and off, side by side per song.

Usage: .venv/bin/python benchmarks/physics_flags.py [--flag island|sensor|sleep] [--split train] [--subset 50]
       [--actor expert] [--workers 2] [--json benchmarks/results/physics_<flag>.json]

The scene's flags (`scene.set_solver_options`, `scene._build_mjcf`), each compared here:
- island (`mjtDisableBit`): mujoco 4.0.1 solves each island of the constraint problem on its own (the
  default since mujoco 3.3.6; robopianist asks for mujoco >= 3.1.1); each of the scene's keys resting
  on its joint limit is an island of its own. Off and on are not the same bits. Both modes run with
  sleep off (sleep needs islands; the scene had islands off before it turned sleep on).
- sensor (`mjtDisableBit`): the hands' sensors (joint torques, actuator velocities and forces,
  touch), which nothing reads; they do not feed back into the dynamics, so off and on must be the
  same bits (the summary counts the songs with identical F1). The scene disables them.
- sleep (`mjtEnableBit`): mujoco 4's sleeping islands: a tree whose velocities stay below
  `opt.sleep_tolerance` is frozen until something awake touches it (the keys may sleep; actuated
  trees, the hands, never do). Mode "sleep" is islands and sleep on, "no_sleep" both off (the
  scene's physics before sleep); `--sleep-tolerance` sets `opt.sleep_tolerance` in the sleep mode
  (default: the scene's, `scene.SLEEP_TOLERANCE`; the first record, physics_sleep_pool25.json, ran
  before the scene set it, at mujoco's 1e-3). Not the same bits.
Modes "<flag>" (computed: a disable flag clear; sleep on) and "no_<flag>" (a disable flag set;
sleep and islands off). Per song, in one worker process: the actor plays the song once to fill its precompute cache, then once per mode (the order
alternating from song to song, so a drifting VM favours neither), and the do-nothing actor plays it
once per mode (the env's physics alone). Reported per mode: the actor's F1 and process CPU-seconds
per 550-step chunk, simulated control steps per step; paired per song: the F1 difference, its
standard error, the median CPU ratio. Where the modes are not the same bits, a rollout diverges
chaotically from the first differing step, so per-song F1 differences are noise around the mean
difference, which is what the numbers say. Written after every song; a rerun with the same settings
keeps the songs done. (The island records, physics_islands_*.json, were written by this script when
it was physics_islands.py and knew that flag only.)
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import mujoco
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from record import REPO, provenance  # noqa: E402

from rp1m_bench.atomic import write_file
from rp1m_bench.env.scene import SLEEP_TOLERANCE
from rp1m_bench.music.splits import split_songs
from rp1m_bench.parallel import fan_out
from rp1m_bench.progress import progress_bar

DISABLE = {"island": int(mujoco.mjtDisableBit.mjDSBL_ISLAND), "sensor": int(mujoco.mjtDisableBit.mjDSBL_SENSOR)}
ENABLE = {"sleep": int(mujoco.mjtEnableBit.mjENBL_SLEEP)}
FLAGS = (*DISABLE, *ENABLE)


def modes(flag: str) -> tuple[str, str]:
    return flag, f"no_{flag}"


def mode_flags(flag: str, disable: int, enable: int) -> dict[str, tuple[int, int]]:
    """Each mode's (opt.disableflags, opt.enableflags), from the scene's own."""
    if flag in DISABLE:
        bit = DISABLE[flag]
        if flag == "island":  # islands alone: no sleep in either mode
            enable &= ~ENABLE["sleep"]
        return {flag: (disable & ~bit, enable), f"no_{flag}": (disable | bit, enable)}
    bit, island = ENABLE[flag], DISABLE["island"]  # mujoco sleeps islands: on with it, off without it
    return {flag: (disable & ~island, enable | bit), f"no_{flag}": (disable | island, enable & ~bit)}


def play_song(song_id: str, index: int, actor_spec: str, flag: str, sleep_tolerance: float | None = None) -> dict:
    """Returns one song's rows: per mode the actor's F1, CPU-s per chunk, simulated steps per step,
    and the do-nothing actor's CPU-s per chunk (each pass `evaluate_song`, on this worker's env)."""
    from rp1m_bench.actors import make_actor
    from rp1m_bench.evaluation.evaluator import evaluate_song
    from rp1m_bench.play import worker_env

    model = worker_env().model  # the env evaluate_song plays on in this process
    flags = model.opt.disableflags, model.opt.enableflags
    tolerance = model.opt.sleep_tolerance
    actor, none = make_actor(actor_spec), make_actor("none")
    bits = mode_flags(flag, *flags)

    def timed(who, mode):
        model.opt.disableflags, model.opt.enableflags = bits[mode]
        model.opt.sleep_tolerance = sleep_tolerance if sleep_tolerance is not None and mode == "sleep" else tolerance
        result = evaluate_song(who, song_id)
        if result.error:
            raise RuntimeError(result.error)
        scale = 550 / result.steps
        return result.metrics["f1"], result.cpu_seconds * scale, result.simulated_steps / result.steps

    out = {}
    try:
        timed(actor, flag)  # fills the actor's precompute cache: every later pass is a cached rollout
        order = list(bits) if index % 2 == 0 else list(bits)[::-1]
        for mode in order:
            f1, cpu, sims = timed(actor, mode)
            out[mode] = {"f1": f1, "cpu_s_per_chunk": cpu, "sims_per_step": sims}
        for mode in order:
            out[mode]["env_only_cpu_s_per_chunk"] = timed(none, mode)[1]
    finally:
        model.opt.disableflags, model.opt.enableflags = flags
        model.opt.sleep_tolerance = tolerance
    return out


def summarise(per_song: dict, flag: str) -> dict:
    rows = list(per_song.values())
    summary = {}
    on, off = modes(flag)
    for mode in (on, off):
        summary[mode] = {k: float(np.median([r[mode][k] for r in rows]))
                         for k in ("cpu_s_per_chunk", "env_only_cpu_s_per_chunk", "sims_per_step")}
        summary[mode]["mean_f1"] = float(np.mean([r[mode]["f1"] for r in rows]))
        summary[mode]["median_f1"] = float(np.median([r[mode]["f1"] for r in rows]))
        summary[mode]["share_f1_ge_0.75"] = float(np.mean([r[mode]["f1"] >= 0.75 for r in rows]))
    diff = np.array([r[off]["f1"] - r[on]["f1"] for r in rows])
    ratio = lambda key: float(np.median([r[off][key] / r[on][key] for r in rows]))  # noqa: E731
    summary["paired"] = {
        "songs": len(rows),
        "f1_diff_mean": float(diff.mean()),
        "f1_diff_se": float(diff.std(ddof=1) / np.sqrt(len(diff))) if len(diff) > 1 else None,
        "songs_higher": int((diff > 0).sum()), "songs_lower": int((diff < 0).sum()),
        "songs_identical": int((diff == 0).sum()),
        "median_cpu_ratio": ratio("cpu_s_per_chunk"),
        "median_env_only_cpu_ratio": ratio("env_only_cpu_s_per_chunk"),
        "median_sims_ratio": ratio("sims_per_step"),
    }
    return summary


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--flag", choices=sorted(FLAGS), default="island", help="the flag compared")
    p.add_argument("--split", default="train")
    p.add_argument("--subset", type=int, default=50, help="a nested pool subset (12, 25, 50, 100, 150; 0: the whole split)")
    p.add_argument("--limit", type=int, default=0, help="only the first N of those songs (0: all)")
    p.add_argument("--actor", default="expert:cache=memory", help="actor spec (the expert's precompute cache in memory)")
    p.add_argument("--sleep-tolerance", type=float,
                   help="opt.sleep_tolerance in the sleep mode (default: the scene's, scene.SLEEP_TOLERANCE)")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--json", help="default: benchmarks/results/physics_<flag>.json")
    args = p.parse_args()

    songs = split_songs(args.split, args.subset or None)[: args.limit or None]
    settings = {"flag": args.flag, "split": args.split, "subset": args.subset, "limit": args.limit, "actor": args.actor,
                "workers": args.workers,
                **({"sleep_tolerance": SLEEP_TOLERANCE if args.sleep_tolerance is None else args.sleep_tolerance}
                   if args.flag == "sleep" else {}),
                "mujoco": mujoco.__version__, "cpu": provenance()["machine"]["cpu"]}
    out = Path(args.json or REPO / f"benchmarks/results/physics_{args.flag}.json")
    per_song = {}
    if out.exists():
        old = json.loads(out.read_text())
        if old.get("settings") == settings:
            per_song = old["per_song"]
    todo = {s: (s, i, args.actor, args.flag, args.sleep_tolerance) for i, s in enumerate(songs) if s not in per_song}

    def write(complete: bool) -> dict | None:
        """Writes the result so far; returns its summary."""
        ordered = {s: per_song[s] for s in songs if s in per_song}
        summary = summarise(ordered, args.flag) if ordered else None
        result = {"benchmark": "physics_flags", "settings": settings, **provenance(), "complete": complete,
                  "summary": summary, "errors": errors, "per_song": ordered}
        text = json.dumps(result, indent=1) + "\n"
        write_file(out, lambda tmp: tmp.write_text(text))
        return summary

    errors = {}
    with progress_bar(True, "songs", len(todo)) as advance:
        for song, row in fan_out(play_song, todo, workers=args.workers):
            if isinstance(row, Exception):
                errors[song] = repr(row)
                print(f"{song}: {row!r}", file=sys.stderr)
            else:
                per_song[song] = row
                write(False)
            advance()
    s = write(not errors and len(per_song) == len(songs))
    if len(per_song) < 2:
        raise SystemExit(f"{len(per_song)} song(s) played: too few to pair ({len(errors)} failed)")
    for mode in modes(args.flag):
        m = s[mode]
        print(f"{mode:11s} F1 mean {m['mean_f1']:.4f} median {m['median_f1']:.4f} >=0.75 {m['share_f1_ge_0.75']:.1%}  "
              f"CPU-s/chunk {m['cpu_s_per_chunk']:.2f} (env only {m['env_only_cpu_s_per_chunk']:.2f})  "
              f"sims/step {m['sims_per_step']:.2f}")
    pr = s["paired"]
    print(f"no_{args.flag} - {args.flag}: F1 {pr['f1_diff_mean']:+.4f} +- {pr['f1_diff_se']:.4f} "
          f"(higher {pr['songs_higher']}, lower {pr['songs_lower']}, identical {pr['songs_identical']}); "
          f"CPU x{pr['median_cpu_ratio']:.3f}, env only x{pr['median_env_only_cpu_ratio']:.3f}")


if __name__ == "__main__":
    main()
