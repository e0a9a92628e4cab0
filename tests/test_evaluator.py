"""The shared evaluator: floors, determinism, and actors that misbehave."""

import numpy as np
import pytest

from rp1m_bench.actors import make_actor, register_actor
from rp1m_bench.errors import ActorError
from rp1m_bench.evaluation import evaluate, evaluate_song

TWINKLE = "robopianist:TwinkleTwinkleRousseau#0"
SCALE = "robopianist:CMajorScaleTwoHands#0"


def test_none_actor_scores_the_share_of_silent_steps():
    from rp1m_bench.music import load_song

    result = evaluate_song("none", TWINKLE)
    song = load_song(TWINKLE)
    silent = float(np.mean(~song.notes.any(axis=1)))
    assert result.error is None and result.steps == 197
    assert result.metrics["f1"] == pytest.approx(silent)
    assert result.metrics["precision"] == 1.0 and result.metrics["onset_f1"] == 0.0


def test_simulated_steps_count_the_envs_steps_and_the_experts_search():
    """An actor without a search simulates each control step once; the expert's one-step search
    adds its simulations and saves the env's steps it offered, and the count reads back."""
    from rp1m_bench.evaluation.evaluator import SongResult

    none = evaluate_song("none", TWINKLE)
    assert none.simulated_steps == none.steps == 197
    expert = make_actor("expert:cache=off")
    result = evaluate_song(expert, TWINKLE)
    adopted = result.steps - (result.simulated_steps - expert.refiner.simulated)
    assert 0 < adopted <= result.steps  # most steps adopt the search's simulation of the kept controls
    assert result.simulated_steps > result.steps
    assert SongResult.from_json(result.to_json()).simulated_steps == result.simulated_steps


def test_same_seed_same_scores_and_processes_agree():
    one = evaluate("random", [TWINKLE, SCALE], seed=3, workers=1, progress=False)
    two = evaluate("random", [TWINKLE, SCALE], seed=3, workers=2, progress=False)
    def scores(results):
        return [{k: v for k, v in r.to_json().items() if k != "cpu_seconds"} for r in results]

    assert scores(one) == scores(two)
    other = evaluate("random", [TWINKLE], seed=4, workers=1, progress=False)
    assert other[0].metrics != one[0].metrics


class _NaNActor:
    name = "nan"

    def reset(self, env, seed):
        self._spec = env.action_spec()
        self._t = 0

    def act(self, observation):
        self._t += 1
        if self._t % 2:
            action = np.full(39, np.nan)
            action[:5] = np.inf
            return action
        return np.full(39, 1e6)


class _CrashActor:
    name = "crash"

    def reset(self, env, seed):
        pass

    def act(self, observation):
        raise RuntimeError("policy exploded")


def test_nan_and_out_of_range_actions_are_repaired_and_flagged():
    result = evaluate_song(_NaNActor(), TWINKLE)
    assert result.error is None and result.flagged
    assert result.nonfinite_actions == 99  # odd steps returned NaN/inf
    assert result.clipped_actions == 197
    # the score is that of what was executed: the repaired actions, replayed, score the same
    from rp1m_bench.music import load_song
    from rp1m_bench.play import episode_seed, rollout, worker_env

    env = worker_env()
    env.set_song(load_song(TWINKLE))
    executed = rollout(env, _NaNActor(), episode_seed(0, TWINKLE)).actions

    class Replay:
        name = "replay"

        def reset(self, env, seed):
            self._t = -1

        def act(self, observation):
            self._t += 1
            return executed[self._t]

    replayed = evaluate_song(Replay(), TWINKLE)
    assert not replayed.flagged and replayed.metrics == result.metrics


def test_a_crashing_actor_fails_its_song_and_the_run_goes_on():
    register_actor("crash", lambda arg: _CrashActor())
    results = evaluate("crash", [TWINKLE, "music21:bach/nope#0"], workers=1, progress=False)
    assert "policy exploded" in results[0].error and results[0].flagged
    assert "no score or MIDI file" in results[1].error
    good = evaluate("none", [TWINKLE, "music21:bach/nope#0"], workers=1, progress=False)
    assert good[0].error is None and good[1].error


def test_unknown_actor():
    with pytest.raises(ActorError, match="unknown actor 'greedy'.*known kinds"):
        make_actor("greedy")
