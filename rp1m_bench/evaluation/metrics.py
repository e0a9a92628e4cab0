"""RoboPianist's key-press precision/recall/F1, vectorized, and a note-onset F1 beside it."""

from __future__ import annotations

import numpy as np

from rp1m_bench.music.goals import MIN_PITCH


def per_step_prf(pressed: np.ndarray, target: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Returns per-step (precision, recall, f1) of (T, K) bool arrays.

    Equal to scikit-learn's precision_recall_fscore_support(average="binary", zero_division=1)
    at every step: a step with nothing due and nothing pressed scores 1, a press on a silent step
    scores precision 0 and F1 0.
    """
    pressed = np.asarray(pressed, dtype=bool).reshape(len(pressed), -1)
    target = np.asarray(target, dtype=bool).reshape(len(target), -1)
    tp = np.sum(pressed & target, axis=1)
    fp = np.sum(pressed & ~target, axis=1)
    fn = np.sum(~pressed & target, axis=1)

    def ratio(num: np.ndarray, den: np.ndarray) -> np.ndarray:
        return np.divide(num, den, out=np.ones(len(num)), where=den > 0)

    return ratio(tp, tp + fp), ratio(tp, tp + fn), ratio(2 * tp, 2 * tp + fp + fn)


def key_press_f1(pressed: np.ndarray, target: np.ndarray) -> dict[str, float]:
    """Returns the episode means of per-step precision, recall and F1 over the 88 keys."""
    p, r, f = per_step_prf(pressed, target)
    return {"precision": float(p.mean()), "recall": float(r.mean()), "f1": float(f.mean())}


def sustain_f1(pressed: np.ndarray, target: np.ndarray) -> dict[str, float]:
    """Returns the episode means of per-step sustain-pedal precision, recall and F1."""
    p, r, f = per_step_prf(np.asarray(pressed).reshape(-1, 1), np.asarray(target).reshape(-1, 1))
    return {"sustain_precision": float(p.mean()), "sustain_recall": float(r.mean()), "sustain_f1": float(f.mean())}


def notes_from_roll(roll: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Returns (intervals in seconds (N, 2), MIDI pitches (N,)) of the runs of True per key."""
    roll = np.asarray(roll, dtype=bool)
    padded = np.zeros((roll.shape[0] + 2, roll.shape[1]), dtype=np.int8)
    padded[1:-1] = roll
    edges = np.diff(padded, axis=0)
    start_t, start_k = np.nonzero(edges == 1)
    end_t, end_k = np.nonzero(edges == -1)
    # nonzero is row-major (time first); sort each by key then time so runs pair up.
    s = np.lexsort((start_t, start_k))
    e = np.lexsort((end_t, end_k))
    intervals = np.stack([start_t[s], end_t[e]], axis=1).astype(np.float64) * dt
    return intervals, start_k[s] + MIN_PITCH


def onset_f1(pressed: np.ndarray, target: np.ndarray, dt: float, tolerance: float = 0.05) -> dict[str, float]:
    """Returns note-level onset precision/recall/F1: struck notes matched to score notes.

    mir_eval's transcription matching with offsets ignored: a struck note counts when it is the
    score note's key and starts within ±`tolerance` seconds of it, each note matched once. With
    no score notes and no strikes the scores are 1 (the key-press metric's zero_division=1).
    """
    import mir_eval

    ref_iv, ref_pitch = notes_from_roll(target, dt)
    est_iv, est_pitch = notes_from_roll(pressed, dt)
    if len(ref_iv) == 0 or len(est_iv) == 0:
        precision = 1.0 if len(est_iv) == 0 else 0.0
        recall = 1.0 if len(ref_iv) == 0 else 0.0
        f1 = 1.0 if len(ref_iv) == len(est_iv) == 0 else 0.0
    else:
        precision, recall, f1, _ = mir_eval.transcription.precision_recall_f1_overlap(
            ref_iv,
            mir_eval.util.midi_to_hz(ref_pitch),
            est_iv,
            mir_eval.util.midi_to_hz(est_pitch),
            onset_tolerance=tolerance,
            offset_ratio=None,
        )
    return {"onset_precision": float(precision), "onset_recall": float(recall), "onset_f1": float(f1)}


def episode_metrics(
    pressed: np.ndarray,
    target: np.ndarray,
    sustain_pressed: np.ndarray,
    sustain_target: np.ndarray,
    dt: float,
) -> dict[str, float]:
    """Returns every metric of one episode: key press, sustain and onset P/R/F1."""
    return {
        **key_press_f1(pressed, target),
        **sustain_f1(sustain_pressed, sustain_target),
        **onset_f1(pressed, target, dt),
    }


def rollout_metrics(episode) -> dict[str, float]:
    """Returns every metric of a `play.Rollout` against its song's goals."""
    song = episode.song
    return episode_metrics(episode.pressed, song.notes, episode.sustain, song.sustain, song.control_timestep)
