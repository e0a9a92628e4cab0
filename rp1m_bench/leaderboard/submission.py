"""Verifying leaderboard submissions (written by `evaluation.submission.make_submission`) by
scoring their checkpoint again.

A submission is plain JSON (schema: `leaderboard/schema.json`); reading one parses JSON and
nothing else. What the checkpoint is comes from the checkpoint (its hash-covered policy.json), the
evaluation seed from the benchmark (EVAL_SEED), the scores from scoring it again. `verify` rejects,
with the reason: a schema violation; training songs, claimed or in the checkpoint, in the OOD split;
a missing or extra song; a checkpoint that is not safetensors or whose hash differs; a policy,
config, training songs, training seed or dataset that the checkpoint's policy.json contradicts; and
a claimed split mean more than MEAN_TOLERANCE, or a claimed song score more than SONG_TOLERANCE, from
what the shared evaluator gives the checkpoint now (key press and onset). Contacts are chaotic: on
another CPU a song re-scores to the same bits or to a nearby value, so the tolerances are set from
an honest re-score's spread (`benchmarks/rescore_spread.py`); what the page shows is always the
verifier's own measurement, never the claim.
"""

from __future__ import annotations

import json
from pathlib import Path

from safetensors import safe_open

from policies.checkpoint import MODEL_FILE, checkpoint_folder, read_meta
from rp1m_bench.atomic import write_json
from rp1m_bench.errors import Rp1mError
from rp1m_bench.evaluation import SPLITS, SUBMITTED_METRICS, score_splits
from rp1m_bench.evaluation.submission import (
    EVAL_SEED,
    checkpoint_sha256,
    file_sha256,
    schema_violation,
    verification_record,
)
from rp1m_bench.music.splits import split_songs

# An honest re-score on another CPU (Intel Xeon -> AMD EPYC) moved split means by up to 0.0081 and
# single songs by up to 0.083 (benchmarks/results/rescore_spread.json); about 2.5x that is allowed.
MEAN_TOLERANCE = 0.02
SONG_TOLERANCE = 0.2


class VerificationError(Rp1mError):
    """A submission that does not hold up; the message says why."""


def read_submission(path: Path) -> dict:
    """Returns a submission's JSON after checking it against the schema (nothing in it is executed)."""
    try:
        data = json.loads(Path(path).read_text())
    except (OSError, ValueError) as exc:
        raise VerificationError(f"{path}: not a readable JSON file ({exc})") from None
    if problem := schema_violation(data):
        raise VerificationError(f"{path}: schema violation at {problem}")
    return data


def check_claims(data: dict) -> None:
    """Raises when the submission's songs are not the benchmark's or its training songs touch OOD."""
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
    try:
        actual = checkpoint_sha256(folder)
    except Rp1mError as exc:
        raise VerificationError(str(exc)) from None
    if actual != data["checkpoint_sha256"]:
        raise VerificationError(f"{folder}: checkpoint sha256 {actual[:12]}… differs from the claimed "
                                f"{data['checkpoint_sha256'][:12]}…")
    return folder


def check_against_checkpoint(data: dict, folder: Path) -> None:
    """Raises unless what the submission says the checkpoint is matches the checkpoint's own
    hash-covered policy.json (policy, config, training songs, training seed, dataset id and its
    file and data hashes), and unless the checkpoint's training songs stay out of the out-of-distribution split."""
    meta = read_meta(folder)
    claims = {
        "policy": (data["policy"], meta.get("policy")),
        "config": (data["config"], meta.get("config")),
        "training_songs": (data["training_songs"], meta.get("training_songs")),
        "seeds/train": (data["seeds"]["train"], meta.get("seed")),
        "dataset/id": (data["dataset"]["id"], meta.get("dataset")),
        "dataset/content_sha256": (data["dataset"]["content_sha256"], meta.get("dataset_sha256")),
        "dataset/data_sha256": (data["dataset"].get("data_sha256"), meta.get("dataset_data_sha256")),
    }
    for field, (claimed, actual) in claims.items():
        if claimed != actual:
            raise VerificationError(f"{field}: the submission says {_short(claimed)}, the checkpoint's policy.json "
                                    f"says {_short(actual)}")
    leaked = sorted(set(meta.get("training_songs", [])) & set(split_songs("ood")))
    if leaked:
        raise VerificationError(f"the checkpoint was trained on out-of-distribution songs: {leaked[:3]}")


def _short(value) -> str:
    text = json.dumps(value)
    return text if len(text) <= 80 else text[:77] + "..."


def check_scores(data: dict, measured: dict) -> None:
    """Raises when a claimed song score is more than SONG_TOLERANCE, or a split's mean more than
    MEAN_TOLERANCE, from the re-measured one; every metric the submission claims is checked."""
    for key in SPLITS:
        claimed = {s["song"]: s for s in data["results"][key]["songs"]}
        for row in measured[key]["songs"]:
            for metric in SUBMITTED_METRICS:
                if metric not in claimed[row["song"]]:
                    continue
                off = abs(claimed[row["song"]][metric] - row[metric])
                if off > SONG_TOLERANCE:
                    raise VerificationError(
                        f"{key}: claimed {metric} of {row['song']} is {claimed[row['song']][metric]:.4f}, "
                        f"the checkpoint scores {row[metric]:.4f} (off by {off:.4f} > {SONG_TOLERANCE})"
                    )
        for metric in SUBMITTED_METRICS:
            if metric not in data["results"][key]:
                continue
            off = abs(data["results"][key][metric] - measured[key][metric])
            if off > MEAN_TOLERANCE:
                raise VerificationError(f"{key}: claimed mean {metric} {data['results'][key][metric]:.4f}, "
                                        f"measured {measured[key][metric]:.4f} (off by {off:.4f} > {MEAN_TOLERANCE})")


def verify(submission: Path, checkpoint: Path, workers: int | None = None, progress: bool = True,
           records: Path | None = None) -> dict:
    """Returns the re-measured results when the submission holds; raises VerificationError otherwise.

    The checkpoint is scored at the benchmark's EVAL_SEED, whatever seed the submission names. With
    `records`, the verification record is written there as `<submission name>.json` (what the
    leaderboard page shows)."""
    data = read_submission(submission)
    check_claims(data)
    folder = check_checkpoint(data, checkpoint)
    check_against_checkpoint(data, folder)
    measured = score_splits(folder, data["inference"], EVAL_SEED, workers, progress)
    check_scores(data, measured)
    if records is not None:
        record = verification_record(data, file_sha256(submission), measured, by="rp1m-bench leaderboard verify")
        write_json(Path(records) / f"{Path(submission).stem}.json", record)
    return measured
