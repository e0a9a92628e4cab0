"""`rp1m-bench leaderboard import`: a grid's cells (`benchmark --results DIR`) onto the leaderboard.

A grid writes, per cell of its table (`DIR/cells/<policy>-<songs>-s<seed>.json`), a submission
(`DIR/submissions/`, same name) and the record of the scores it measured when it scored that cell's
checkpoint (`DIR/verified/`). Importing copies both under `leaderboard/`, renamed
`<policy>-<songs>-<tag>-s<seed>.json` so that tables of different recipes sit side by side, and the
floors when the board has none. Nothing is re-scored and nothing is edited: a record counts only for
the exact bytes it names (`submission_sha256`) at the benchmark's evaluation seed, so an imported
cell shows its grid's measurement, or is refused here with the reason.
"""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

from rp1m_bench.atomic import write_file
from rp1m_bench.evaluation.submission import RECORD_SCHEMA, file_sha256
from rp1m_bench.leaderboard.render import RECORDS, record_problem
from rp1m_bench.leaderboard.submission import VerificationError, read_submission

TAG = re.compile(r"[a-z0-9]+(?:[.-][a-z0-9]+)*")
SAME_MEASUREMENT = ("schema", "submission_sha256", "checkpoint_sha256", "eval_seed", "results")


def _read_record(path: Path) -> dict:
    try:
        data = json.loads(Path(path).read_text())
    except (OSError, ValueError) as exc:
        raise VerificationError(f"{path}: not a readable JSON file ({exc})") from None
    if not isinstance(data, dict) or data.get("schema") != RECORD_SCHEMA:
        raise VerificationError(f"{path}: not a verification record (schema {RECORD_SCHEMA})")
    return data


def _cell_plan(src: Path, results: Path, tag: str | None, on_board: dict[str, str]) -> tuple[dict, list[tuple[Path, Path]]]:
    """Returns one cell's verification record and its (source, board path) copies, record first,
    after every check."""
    data = read_submission(src)
    policy, songs, seed = data["policy"], len(data["training_songs"]), data["seeds"]["train"]
    name = f"{policy}-{songs}-s{seed}.json"
    if src.name != name:
        raise VerificationError(f"{src}: a grid cell of {policy} on {songs} songs, seed {seed} is named {name}")
    if not (results / "cells" / name).exists():
        raise VerificationError(f"{src}: not a cell of this grid's table (no {results / 'cells' / name}); "
                                "delete the stale submission or rerun its cell")
    record_path = results / RECORDS / name
    if not record_path.exists():
        raise VerificationError(f"{src}: no verification record at {record_path}")
    record = _read_record(record_path)
    sha = file_sha256(src)
    why = record_problem(record, sha)
    if why is not None:
        raise VerificationError(f"{record_path}: does not verify {name}: {why}; rerun the cell's scoring")
    target = name if tag is None else f"{policy}-{songs}-{tag}-s{seed}.json"
    if on_board.get(sha, target) != target:
        raise VerificationError(f"{src}: already on the board as submissions/{on_board[sha]}")
    return record, [(record_path, Path(RECORDS) / target), (src, Path("submissions") / target)]


def import_grid(results: Path, board: Path, tag: str | None) -> list[Path]:
    """Copies every cell of the grid at `results` (its submission and verification record) to
    `board`, named with `tag` (e.g. "dart-k8"; None keeps the grid's names), and the grid's floors
    when the board has none; returns the board's paths of the cells' submissions. Any cell that does
    not hold up (see the module docstring), or a name on the board holding another submission or
    another measurement, raises VerificationError before anything is copied; what is already there
    unchanged is left as it is."""
    if tag is not None and not TAG.fullmatch(tag):
        raise VerificationError(f"tag {tag!r}: use lower-case letters and digits, in parts joined by single '.' or '-' "
                                "(e.g. dart-k8)")
    results, board = Path(results), Path(board)
    sources = sorted((results / "submissions").glob("*.json"))
    if not sources:
        raise VerificationError(f"{results}: no grid submissions in {results / 'submissions'}")
    on_board = {file_sha256(p): p.name for p in sorted((board / "submissions").glob("*.json"))}
    plan, cells = [], []
    for src in sources:
        record, copies = _cell_plan(src, results, tag, on_board)
        for a, rel in copies:
            b = board / rel
            is_record = rel.parts[0] == RECORDS
            if not is_record:
                cells.append(b)
            if b.exists() and b.read_bytes() != a.read_bytes():
                theirs = _read_record(b) if is_record else {}
                if not is_record or any(record.get(k) != theirs.get(k) for k in SAME_MEASUREMENT):
                    raise VerificationError(f"{b}: already on the board and different from {a}")
                continue  # the same measurement, recorded in other words: the board keeps its record
            plan.append((a, b))
    if (results / "floors.json").exists() and not (board / "floors.json").exists():
        plan.append((results / "floors.json", board / "floors.json"))
    for a, b in plan:  # each cell's record before its submission: a kill leaves no unverified row
        if not b.exists():
            b.parent.mkdir(parents=True, exist_ok=True)
            write_file(b, lambda tmp, a=a: shutil.copyfile(a, tmp))
    return cells
