"""Scoring: RoboPianist's key-press F1 and a note-onset F1 (`metrics`), and the shared evaluator
that rolls any actor out on songs and scores it (`evaluator`)."""

from rp1m_bench.evaluation.evaluator import (
    METRIC_KEYS,
    SPLITS,
    SUBMITTED_METRICS,
    SongResult,
    check_inference,
    evaluate,
    evaluate_song,
    evaluation_report,
    mean_metrics,
    policy_actor_spec,
    score_actor,
    score_splits,
)
from rp1m_bench.evaluation.metrics import (
    episode_metrics,
    key_press_f1,
    onset_f1,
    per_step_prf,
    rollout_metrics,
    sustain_f1,
)

__all__ = [
    "METRIC_KEYS", "SPLITS", "SUBMITTED_METRICS", "SongResult", "check_inference", "episode_metrics", "evaluate",
    "evaluate_song", "evaluation_report", "key_press_f1", "mean_metrics", "onset_f1", "per_step_prf", "policy_actor_spec", "rollout_metrics",
    "score_actor", "score_splits", "sustain_f1",
]
