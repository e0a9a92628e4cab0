"""The key-press metric equals scikit-learn's per-step binary P/R/F1 with zero_division=1."""

import numpy as np
import pytest
from sklearn.metrics import precision_recall_fscore_support

from rp1m_bench.evaluation.metrics import key_press_f1, notes_from_roll, onset_f1, per_step_prf, sustain_f1


def _sklearn(pressed, target):
    out = [
        precision_recall_fscore_support(t, p, average="binary", zero_division=1)[:3]
        for p, t in zip(pressed.astype(float), target.astype(float))
    ]
    return np.array(out).T


@pytest.mark.parametrize("density", [0.0, 0.02, 0.1, 0.5])
def test_per_step_prf_equals_sklearn(density):
    rng = np.random.default_rng(int(density * 100))
    pressed = rng.random((300, 88)) < density
    target = rng.random((300, 88)) < density
    target[:20] = False  # silent steps, some with presses
    pressed[:10] = False  # silent steps with nothing pressed
    ours = np.array(per_step_prf(pressed, target))
    np.testing.assert_allclose(ours, _sklearn(pressed, target), atol=1e-12)


def test_edge_cases_match_robopianist_convention():
    silent = np.zeros((1, 88), bool)
    press = silent.copy()
    press[0, 5] = True
    # nothing due, nothing pressed: 1; a press on a silent step: precision 0, F1 0
    assert key_press_f1(silent, silent) == {"precision": 1.0, "recall": 1.0, "f1": 1.0}
    assert key_press_f1(press, silent) == {"precision": 0.0, "recall": 1.0, "f1": 0.0}
    assert key_press_f1(silent, press) == {"precision": 1.0, "recall": 0.0, "f1": 0.0}
    s = sustain_f1(np.array([0, 1, 1, 0]), np.array([0, 1, 0, 1]))
    assert s == {"sustain_precision": 0.75, "sustain_recall": 0.75, "sustain_f1": 0.5}


def test_notes_from_roll_pairs_runs_per_key():
    roll = np.zeros((6, 88), bool)
    roll[0:2, 3] = True
    roll[3:6, 3] = True
    roll[1:4, 10] = True
    intervals, pitches = notes_from_roll(roll, 0.05)
    assert pitches.tolist() == [24, 24, 31]
    np.testing.assert_allclose(intervals, [[0.0, 0.1], [0.15, 0.3], [0.05, 0.2]])


def test_onset_f1_matches_within_one_step_only():
    target = np.zeros((20, 88), bool)
    target[2:5, 40] = True
    target[10:12, 44] = True
    late = np.zeros_like(target)
    late[3:6, 40] = True  # 50 ms late: matched
    late[13:15, 44] = True  # 150 ms late: not matched
    scores = onset_f1(late, target, 0.05)
    assert scores == pytest.approx({"onset_precision": 0.5, "onset_recall": 0.5, "onset_f1": 0.5})
    assert onset_f1(np.zeros_like(target), np.zeros_like(target), 0.05)["onset_f1"] == 1.0
    assert onset_f1(np.zeros_like(target), target, 0.05)["onset_recall"] == 0.0
