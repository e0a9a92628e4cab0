"""The RP1M paper's reported results (CoRL 2024, Table 2): the reference values beside the
benchmark table and on the leaderboard, as reported, not re-measured (on the paper's own songs)."""

from __future__ import annotations

PAPER_SONGS = (12, 25, 50, 100, 150)
PAPER_NAMES = {"bc-mlp": "BC-MLP", "bet": "BeT", "dp-u": "DP-U", "dp-t": "DP-T"}
PAPER_TABLE_2 = {  # policy -> (in-distribution F1, out-of-distribution F1) at PAPER_SONGS
    "bc-mlp": ((0.529, 0.315, 0.319, 0.193, 0.250), (0.079, 0.119, 0.100, 0.108, 0.187)),
    "bet": ((0.062, 0.080, 0.065, 0.078, 0.088), (0.094, 0.110, 0.111, 0.120, 0.125)),
    "dp-u": ((0.539, 0.541, 0.546, 0.505, 0.454), (0.181, 0.189, 0.198, 0.215, 0.256)),
    "dp-t": ((0.357, 0.304, 0.297, 0.301, 0.318), (0.186, 0.210, 0.230, 0.291, 0.316)),
}


def paper_f1(policy: str, songs: int, split: str) -> float | None:
    """Returns the paper's F1 for a policy at a song count on split "id" or "ood", if it reports one."""
    if policy not in PAPER_TABLE_2 or songs not in PAPER_SONGS or split not in ("id", "ood"):
        return None
    return PAPER_TABLE_2[policy][split == "ood"][PAPER_SONGS.index(songs)]
