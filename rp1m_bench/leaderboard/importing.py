"""`rp1m-bench leaderboard import`: a grid's cells (`benchmark --results DIR`) onto the leaderboard.

A grid writes, per cell, a submission (`DIR/submissions/<policy>-<songs>-s<seed>.json`) and the
record of the scores it measured when it scored that cell's checkpoint (`DIR/verified/`). Importing
copies both under `leaderboard/`, renamed `<policy>-<songs>-<tag>-s<seed>.json` so that tables of
different recipes sit side by side. Nothing is re-scored and nothing is edited: a record counts
only for the exact bytes it names (`submission_sha256`), so a copy either shows its grid's
measurement or is refused here.
"""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

from rp1m_bench.evaluation.submission import RECORD_SCHEMA, file_sha256
from rp1m_bench.leaderboard.render import RECORDS
from rp1m_bench.leaderboard.submission import VerificationError, read_submission

TAG = re.compile(r"[a-z0-9][a-z0-9.-]*")
CELL = re.compile(r"(?P<cell>.+)-(?P<seed>s\d+)\.json")


def import_grid(results: Path, board: Path, tag: str) -> list[Path]:
    """Copies every cell submission of the grid at `results` and its verification record to `board`,
    named with `tag` (e.g. "dart-k8"); returns the board's paths of those submissions. A cell whose record is
    missing or is of other bytes, or whose name on the board holds a different file, raises
    VerificationError before anything is copied; identical files already there are left as they are."""
    if not TAG.fullmatch(tag):
        raise VerificationError(f"tag {tag!r}: use lower-case letters, digits, '.' and '-' (e.g. dart-k8)")
    results, board = Path(results), Path(board)
    sources = sorted((results / "submissions").glob("*.json"))
    if not sources:
        raise VerificationError(f"{results}: no grid submissions in {results / 'submissions'}")
    plan = []
    for src in sources:
        read_submission(src)  # schema-checked: the board accepts nothing else
        record = results / RECORDS / src.name
        if not record.exists():
            raise VerificationError(f"{src}: no verification record at {record}")
        data = json.loads(record.read_text())
        if data.get("schema") != RECORD_SCHEMA or data.get("submission_sha256") != file_sha256(src):
            raise VerificationError(f"{record}: not the record of {src.name}'s bytes (edited after the grid scored it?)")
        match = CELL.fullmatch(src.name)
        if match is None:
            raise VerificationError(f"{src}: not a grid cell's name (<policy>-<songs>-s<seed>.json)")
        name = f"{match['cell']}-{tag}-{match['seed']}.json"
        for a, b in ((src, board / "submissions" / name), (record, board / RECORDS / name)):
            if b.exists() and b.read_bytes() != a.read_bytes():
                raise VerificationError(f"{b}: already on the board and different from {a}; pick another tag")
            plan.append((a, b))
    for a, b in plan:
        if not b.exists():
            b.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(a, b)
    return [b for _, b in plan if b.parent.name == "submissions"]
