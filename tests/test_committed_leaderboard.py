"""The committed leaderboard holds up: its small baseline checkpoint (BC-MLP, safetensors, in the
repo) re-verifies end to end on the real splits, and the committed page is the one its records give."""

import json
import shutil
from pathlib import Path

from rp1m_bench.leaderboard import render, verify

BOARD = Path(__file__).resolve().parents[1] / "leaderboard"
NAME = "bc-mlp-12-dart-k4"


def test_the_committed_baseline_submission_reverifies(tmp_path):
    measured = verify(BOARD / "submissions" / f"{NAME}.json", BOARD / "checkpoints" / NAME, workers=2,
                      progress=False, records=tmp_path)
    committed = json.loads((BOARD / "verified" / f"{NAME}.json").read_text())
    for split in ("in_distribution", "out_of_distribution"):
        assert abs(measured[split]["f1"] - committed["results"][split]["f1"]) <= 0.005
    assert json.loads((tmp_path / f"{NAME}.json").read_text())["submission_sha256"] == committed["submission_sha256"]


def test_the_committed_page_is_what_the_records_give(tmp_path):
    board = tmp_path / "leaderboard"
    for part in ("submissions", "verified"):
        shutil.copytree(BOARD / part, board / part)
    shutil.copy(BOARD / "floors.json", board / "floors.json")
    readme, page, _ = render(board)
    assert readme.read_text() == (BOARD / "README.md").read_text()
    assert page.read_text() == (BOARD / "index.html").read_text()
