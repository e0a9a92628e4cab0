"""The leaderboard: submissions from real scores, verified by re-scoring, rendered as a page."""

from rp1m_bench.evaluation.submission import make_submission
from rp1m_bench.leaderboard.importing import import_grid
from rp1m_bench.leaderboard.render import leaderboard_rows, render
from rp1m_bench.leaderboard.submission import VerificationError, read_submission, verify

__all__ = ["VerificationError", "import_grid", "leaderboard_rows", "make_submission", "read_submission", "render", "verify"]
