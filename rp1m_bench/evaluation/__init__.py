"""The shared evaluator: RoboPianist's key-press F1 and a note-onset F1, for any actor."""

from rp1m_bench.evaluation.actors import FLOORS, Actor, make_actor, register_actor
from rp1m_bench.evaluation.evaluator import (
    METRIC_KEYS,
    Rollout,
    SongResult,
    evaluate,
    evaluate_song,
    mean_metrics,
    rollout,
    song_seed,
)
from rp1m_bench.evaluation.metrics import episode_metrics, key_press_f1, onset_f1, per_step_prf, sustain_f1

__all__ = [
    "FLOORS", "METRIC_KEYS", "Actor", "Rollout", "SongResult", "episode_metrics", "evaluate",
    "evaluate_song", "key_press_f1", "make_actor", "mean_metrics", "onset_f1", "per_step_prf",
    "register_actor", "rollout", "song_seed", "sustain_f1",
]
