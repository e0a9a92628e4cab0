"""A scored policy checkpoint as a leaderboard submission: plain JSON (`leaderboard/schema.json`)
holding what the checkpoint is (its hash, config, training songs, dataset) and its scores from
the shared evaluator on both splits; and the verification record of a submission: the scores the
evaluator measured for its checkpoint, with the code commit and the date. The benchmark writes
both for each cell it trains and scores; `leaderboard verify` writes records for submissions from
anyone; the leaderboard page shows only what a record measured."""

from __future__ import annotations

import hashlib
import json
import subprocess
from datetime import datetime, timezone
from pathlib import Path

import jsonschema
import mujoco

import rp1m_bench
from policies.checkpoint import META_FILE, MODEL_FILE, checkpoint_folder, read_meta
from rp1m_bench.errors import Rp1mError
from rp1m_bench.evaluation.evaluator import score_splits

SCHEMA_ID = "rp1m-leaderboard/1"
# The benchmark's evaluation seed: every submission is scored, and verified, with episodes seeded
# from it (`play.episode_seed(EVAL_SEED, song)`), so that nobody can try seeds and keep the best.
EVAL_SEED = 0
RECORD_SCHEMA = "rp1m-verification/1"


def checkpoint_sha256(folder: Path) -> str:
    """Returns the sha256 of a checkpoint: its weights file, then its metadata file."""
    digest = hashlib.sha256()
    for name in (MODEL_FILE, META_FILE):
        path = Path(folder) / name
        if not path.exists():
            raise Rp1mError(f"{folder}: no {name}; not an rp1m policy checkpoint")
        digest.update(path.read_bytes())
        digest.update(b"\0")
    return digest.hexdigest()


def git_version() -> str | None:
    """Returns the short commit of the code that runs, or None outside a git checkout."""
    try:
        out = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=Path(__file__).parent,
                             capture_output=True, text=True, timeout=10)
        return out.stdout.strip() or None
    except (OSError, subprocess.SubprocessError):
        return None


def schema_path() -> Path:
    return Path(__file__).resolve().parents[2] / "leaderboard" / "schema.json"


def schema_violation(data: dict, scored: bool = True) -> str | None:
    """Returns a submission's first violation of `leaderboard/schema.json` ("where: what"), or
    None; `scored=False` checks everything but the results (before scoring)."""
    schema = json.loads(schema_path().read_text())
    if not scored:
        schema["required"] = [key for key in schema["required"] if key != "results"]
        data = {key: value for key, value in data.items() if key != "results"}
    errors = sorted(jsonschema.Draft202012Validator(schema).iter_errors(data), key=lambda e: list(e.path))
    if not errors:
        return None
    return f"{'/'.join(map(str, errors[0].path)) or '(top level)'}: {errors[0].message}"


def make_submission(checkpoint: Path, method: str | None = None, inference: str | None = None,
                    workers: int | None = None, progress: bool = True, results: dict | None = None) -> dict:
    """Returns a submission for a trained checkpoint, with scores from the shared evaluator at the
    benchmark's EVAL_SEED. What the checkpoint is (policy, config, training songs, dataset id and
    content hash, training seed) is copied from its hash-covered policy.json.

    `results` (what `score_splits` returned for this checkpoint and inference at EVAL_SEED) saves scoring again.
    A submission the schema would refuse (a method over 100 characters, ...) is an error before scoring.
    """
    folder = checkpoint_folder(checkpoint)
    meta = read_meta(folder)
    data = {
        "schema": SCHEMA_ID,
        "method": method or f"{meta['policy']} ({len(meta.get('training_songs', []))} songs)",
        "policy": meta["policy"],
        "config": meta["config"],
        "checkpoint_sha256": checkpoint_sha256(folder),
        "dataset": {"id": meta.get("dataset", "unknown"), "content_sha256": meta.get("dataset_sha256"),
                    **({"data_sha256": meta["dataset_data_sha256"]} if "dataset_data_sha256" in meta else {})},
        "code_version": code_version(),
        "training_songs": meta.get("training_songs", []),
        "seeds": {"train": int(meta.get("seed", 0)), "eval": EVAL_SEED},
        "inference": inference,
        "created": datetime.now(timezone.utc).isoformat(timespec="seconds"),
    }
    _check_schema(data, folder, scored=False)
    data["results"] = results or score_splits(folder, inference, EVAL_SEED, workers, progress)
    _check_schema(data, folder)
    return data


def _check_schema(data: dict, folder: Path, scored: bool = True) -> None:
    if problem := schema_violation(data, scored):
        raise Rp1mError(f"submission for {folder} would break leaderboard/schema.json at {problem}")


def file_sha256(path: Path) -> str:
    """Returns the sha256 of a file's bytes (a submission's, in its verification record)."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def code_version() -> dict:
    """Returns the code that scores: rp1m_bench's version, its git commit, and the MuJoCo release (the
    physics: 4.1.0 scored 12 of 150 pool songs up to 0.03 F1 off 4.0.1, mujoco_versions_pool150.json)."""
    return {"rp1m_bench": rp1m_bench.__version__, "git": git_version(), "mujoco": mujoco.__version__}


def scored_under(record: dict) -> str | None:
    """Returns the MuJoCo release a submission, record or grid cell was scored under; None for those
    scored before the release was recorded (MuJoCo 4.0.1 and earlier)."""
    return (record.get("code_version") or {}).get("mujoco")


def verification_record(submission: dict, submission_sha256: str, measured: dict, by: str,
                        eval_seed: int = EVAL_SEED) -> dict:
    """Returns the record of a verified submission: the measured scores (per song and mean, both
    splits), the checkpoint's hash, the seed, the code that measured them and when."""
    return {
        "schema": RECORD_SCHEMA, "submission_sha256": submission_sha256, "method": submission["method"],
        "policy": submission["policy"], "training_songs": len(submission["training_songs"]),
        "checkpoint_sha256": submission["checkpoint_sha256"], "inference": submission["inference"],
        "eval_seed": eval_seed, "results": measured, "by": by,
        "code_version": code_version(),
        "verified": datetime.now(timezone.utc).isoformat(timespec="seconds"),
    }
