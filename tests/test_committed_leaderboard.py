"""The committed leaderboard holds up: its checkpoints (safetensors, in the repo) re-verify end to
end on the real splits — the small 12-song baseline in the default suite, the others with -m slow —
and the committed page is the one its records give."""

import json
import shutil
from pathlib import Path

import pytest

from rp1m_bench.leaderboard import render, verify
from rp1m_bench.leaderboard.submission import MEAN_TOLERANCE

BOARD = Path(__file__).resolve().parents[1] / "leaderboard"
DEFAULT = "bc-mlp-12-dart-k4"
COMMITTED = sorted(p.name for p in (BOARD / "checkpoints").iterdir() if p.is_dir())


@pytest.mark.parametrize("name", [n if n == DEFAULT else pytest.param(n, marks=pytest.mark.slow) for n in COMMITTED])
def test_a_committed_submission_reverifies(tmp_path, name):
    measured = verify(BOARD / "submissions" / f"{name}.json", BOARD / "checkpoints" / name, workers=2,
                      progress=False, records=tmp_path)
    committed = json.loads((BOARD / "verified" / f"{name}.json").read_text())
    for split in ("in_distribution", "out_of_distribution"):
        assert abs(measured[split]["f1"] - committed["results"][split]["f1"]) <= MEAN_TOLERANCE
    assert json.loads((tmp_path / f"{name}.json").read_text())["submission_sha256"] == committed["submission_sha256"]


def test_every_committed_checkpoint_has_its_submission_and_record():
    assert DEFAULT in COMMITTED
    for name in COMMITTED:
        assert (BOARD / "submissions" / f"{name}.json").exists() and (BOARD / "verified" / f"{name}.json").exists()


def test_the_committed_page_is_what_the_records_give(tmp_path):
    board = tmp_path / "leaderboard"
    for part in ("submissions", "verified"):
        shutil.copytree(BOARD / part, board / part)
    shutil.copy(BOARD / "floors.json", board / "floors.json")
    readme, page, _ = render(board)
    assert readme.read_text() == (BOARD / "README.md").read_text()
    assert page.read_text() == (BOARD / "index.html").read_text()
