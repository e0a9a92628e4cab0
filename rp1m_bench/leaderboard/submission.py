"""Leaderboard submissions: written from a checkpoint's real scores, verified by scoring it again.

A submission is plain JSON (schema: `leaderboard/schema.json`); reading one parses JSON and
nothing else. `verify` rejects, with the reason: a schema violation, training songs in the OOD
split, a missing or extra song, a checkpoint that is not safetensors or whose hash differs, and any
claimed score more than 0.005 from what the shared evaluator gives the checkpoint now.
"""

from __future__ import annotations

import hashlib
import json
import subprocess
from datetime import datetime, timezone
from pathlib import Path

from rp1m_bench.errors import Rp1mError

SCHEMA_ID = "rp1m-leaderboard/1"
TOLERANCE = 0.005
SPLITS = {"in_distribution": "id", "out_of_distribution": "ood"}


class VerificationError(Rp1mError):
    """A submission that does not hold up; the message says why."""


def schema_path() -> Path:
    return Path(__file__).resolve().parents[2] / "leaderboard" / "schema.json"


def checkpoint_sha256(folder: Path) -> str:
    """Returns the sha256 of a checkpoint: its weights file, then its metadata file."""
    from policies.checkpoint import META_FILE, MODEL_FILE

    digest = hashlib.sha256()
    for name in (MODEL_FILE, META_FILE):
        path = Path(folder) / name
        if not path.exists():
            raise VerificationError(f"{folder}: no {name}; not an rp1m policy checkpoint")
        digest.update(path.read_bytes())
        digest.update(b"\0")
    return digest.hexdigest()


def dataset_sha256(root: Path) -> str | None:
    """Returns the sha256 of a dataset's info and data files, or None when it is not on this machine."""
    root = Path(root)
    if not (root / "meta" / "info.json").exists():
        return None
    digest = hashlib.sha256()
    for path in [root / "meta" / "info.json", *sorted((root / "data").rglob("*.parquet"))]:
        digest.update(str(path.relative_to(root)).encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def _git_version() -> str | None:
    try:
        out = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=Path(__file__).parent,
                             capture_output=True, text=True, timeout=10)
        return out.stdout.strip() or None
    except (OSError, subprocess.SubprocessError):
        return None


def _actor(folder: Path, inference: str | None) -> str:
    if inference is None:
        return f"policy:{folder}"
    if inference == "ddpm":
        return f"policy:{folder},inference=ddpm"
    return f"policy:{folder},inference=ddim,steps={int(inference.split('-')[1])}"


def score_splits(folder: Path, inference: str | None, seed: int, workers: int | None,
                 progress: bool = False) -> dict:
    """Returns the results block of a submission: per-song and mean scores on both splits."""
    from rp1m_bench.evaluation import evaluate, mean_metrics
    from rp1m_bench.music.splits import split_songs

    results = {}
    for key, split in SPLITS.items():
        scored = evaluate(_actor(folder, inference), split_songs(split), seed=seed, workers=workers,
                          progress=progress)
        failed = [r for r in scored if r.error]
        if failed:
            raise Rp1mError(f"evaluating {folder} failed on {failed[0].song}: {failed[0].error}")
        means = mean_metrics(scored)
        results[key] = {
            "f1": means["f1"], "precision": means["precision"], "recall": means["recall"],
            "onset_f1": means["onset_f1"],
            "songs": [{"song": r.song, **{k: r.metrics[k] for k in ("precision", "recall", "f1")}} for r in scored],
        }
    return results


def make_submission(checkpoint: Path, method: str | None = None, inference: str | None = None,
                    seed: int = 0, workers: int | None = None, progress: bool = True,
                    results: dict | None = None) -> dict:
    """Returns a submission for a trained checkpoint, with scores from the shared evaluator.

    `results` (what `score_splits` returned for this checkpoint, inference and seed) saves scoring again.
    """
    import rp1m_bench
    from policies.checkpoint import read_meta
    from rp1m_bench.train.actor import checkpoint_folder

    folder = checkpoint_folder(checkpoint)
    meta = read_meta(folder)
    return {
        "schema": SCHEMA_ID,
        "method": method or f"{meta['policy']} ({len(meta.get('training_songs', []))} songs)",
        "policy": meta["policy"],
        "config": meta["config"],
        "checkpoint_sha256": checkpoint_sha256(folder),
        "dataset": {"id": meta.get("dataset", "unknown"),
                    "content_sha256": dataset_sha256(meta["dataset_root"]) if meta.get("dataset_root") else None},
        "code_version": {"rp1m_bench": rp1m_bench.__version__, "git": _git_version()},
        "training_songs": meta.get("training_songs", []),
        "seeds": {"train": int(meta.get("seed", 0)), "eval": seed},
        "inference": inference,
        "created": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "results": results or score_splits(folder, inference, seed, workers, progress),
    }


def read_submission(path: Path) -> dict:
    """Returns a submission's JSON after checking it against the schema (nothing in it is executed)."""
    import jsonschema

    try:
        data = json.loads(Path(path).read_text())
    except (OSError, ValueError) as exc:
        raise VerificationError(f"{path}: not a readable JSON file ({exc})") from None
    schema = json.loads(schema_path().read_text())
    errors = sorted(jsonschema.Draft202012Validator(schema).iter_errors(data), key=lambda e: list(e.path))
    if errors:
        where = "/".join(map(str, errors[0].path)) or "(top level)"
        raise VerificationError(f"{path}: schema violation at {where}: {errors[0].message}")
    return data


def check_claims(data: dict) -> None:
    """Raises when the submission's songs are not the benchmark's or its training songs touch OOD."""
    from rp1m_bench.music.splits import split_songs

    ood = set(split_songs("ood"))
    leaked = sorted(set(data["training_songs"]) & ood)
    if leaked:
        raise VerificationError(f"training songs overlap the out-of-distribution split: {leaked[:3]}")
    for key, split in SPLITS.items():
        claimed = [s["song"] for s in data["results"][key]["songs"]]
        expected = split_songs(split)
        missing = [s for s in expected if s not in claimed]
        if missing:
            raise VerificationError(f"{key}: missing song {missing[0]} ({len(missing)} of {len(expected)} missing)")
        extra = [s for s in claimed if s not in expected]
        if extra or len(claimed) != len(set(claimed)):
            raise VerificationError(f"{key}: songs not in the split, or repeated: {extra[:3] or claimed}")


def check_checkpoint(data: dict, checkpoint: Path) -> Path:
    """Returns the checkpoint folder after checking that it is safetensors and has the claimed hash."""
    from safetensors import safe_open

    from policies.checkpoint import MODEL_FILE
    from rp1m_bench.train.actor import checkpoint_folder

    folder = checkpoint_folder(checkpoint)
    weights = folder / MODEL_FILE
    if not weights.exists():
        found = sorted(p.name for p in Path(folder).glob("*"))
        raise VerificationError(f"{folder}: no {MODEL_FILE} (found {found}); only safetensors checkpoints are accepted")
    try:
        with safe_open(str(weights), framework="pt") as f:
            f.keys()
    except Exception as exc:
        raise VerificationError(f"{weights}: not a safetensors file ({type(exc).__name__})") from None
    actual = checkpoint_sha256(folder)
    if actual != data["checkpoint_sha256"]:
        raise VerificationError(f"{folder}: checkpoint sha256 {actual[:12]}… differs from the claimed "
                                f"{data['checkpoint_sha256'][:12]}…")
    return folder


def verify(submission: Path, checkpoint: Path, workers: int | None = None, progress: bool = True) -> dict:
    """Returns the re-measured results when the submission holds; raises VerificationError otherwise."""
    data = read_submission(submission)
    check_claims(data)
    folder = check_checkpoint(data, checkpoint)
    measured = score_splits(folder, data["inference"], data["seeds"]["eval"], workers, progress)
    for key in SPLITS:
        claimed = {s["song"]: s for s in data["results"][key]["songs"]}
        for row in measured[key]["songs"]:
            for metric in ("precision", "recall", "f1"):
                off = abs(claimed[row["song"]][metric] - row[metric])
                if off > TOLERANCE:
                    raise VerificationError(
                        f"{key}: claimed {metric} of {row['song']} is {claimed[row['song']][metric]:.4f}, "
                        f"the checkpoint scores {row[metric]:.4f} (off by {off:.4f} > {TOLERANCE})"
                    )
        for metric in ("precision", "recall", "f1"):
            off = abs(data["results"][key][metric] - measured[key][metric])
            if off > TOLERANCE:
                raise VerificationError(f"{key}: claimed mean {metric} {data['results'][key][metric]:.4f}, "
                                        f"measured {measured[key][metric]:.4f}")
    return measured
