"""DAgger with the training-free expert: the policy plays, the expert labels every state, training
continues on the aggregate; resumable per round."""

import json

import numpy as np
import pytest
from conftest import make_world

from rp1m_bench.dataset import episodes_table, open_dataset
from rp1m_bench.evaluation import evaluate, mean_metrics
from rp1m_bench.train import DaggerSettings, run_dagger


@pytest.fixture(scope="module")
def world(tmp_path_factory):
    mp = pytest.MonkeyPatch()
    yield make_world(tmp_path_factory.mktemp("world"), mp)
    mp.undo()


def settings(world, out, rounds):
    return DaggerSettings(policy="bc-mlp", songs=2, rounds=rounds, root=world["root"], out=out, beta=0.5,
                          beta_decay=0.5, steps=20, steps_per_round=10, batch_size=64,
                          overrides={"hidden_dims": [32]}, workers=1, progress=False)


def test_rounds_label_the_policys_states_and_resume(world, tmp_path):
    out = tmp_path / "dagger"
    first = run_dagger(settings(world, out, rounds=1))
    assert [r["round"] for r in first["rounds"]] == [0, 1]
    hash_1 = episodes_table(out / "round-1" / "rp1m")["learner"].iloc[0]
    report = run_dagger(settings(world, out, rounds=2))  # rounds 0-1 are kept, round 2 is added
    rounds = report["rounds"]
    assert rounds[:2] == first["rounds"] and [r["round"] for r in rounds] == [0, 1, 2]
    assert [r["beta"] for r in rounds] == [1.0, 0.5, 0.25] and [r["step"] for r in rounds] == [20, 30, 40]
    assert [r["episodes"] for r in rounds] == [3, 5, 7] and [r["labelled_episodes"] for r in rounds] == [0, 2, 4]
    last = evaluate(f"policy:{out / 'policy'}", ["midi:m3#0"], seed=0, workers=1, progress=False)
    assert rounds[-1]["ood_f1"] == mean_metrics(last)["f1"]  # each round's score is the evaluator's, of that round's policy
    assert json.loads((out / "dagger.json").read_text())["rounds"] == rounds and (out / "dagger.png").exists()

    table = episodes_table(out / "round-2" / "rp1m")
    assert set(table["dagger_round"]) == {2} and set(table["beta"]) == {0.25}
    hash_2 = table["learner"].iloc[0]
    assert len(hash_2) == 64 and hash_2 != hash_1  # the policy that played changed between rounds
    # the labels are the expert's: where the policy's action was executed they differ from it
    ds = open_dataset(out / "round-2" / "rp1m")
    same = np.mean([np.array_equal(ds[i]["action"].numpy(), ds[i]["executed_action"].numpy()) for i in range(len(ds))])
    assert 0.1 < same < 0.45  # β = 0.25 of the steps executed the expert's action
    merged = episodes_table(out / "data" / "rp1m")
    assert list(merged["dagger_round"]) == [-1, -1, -1, 1, 1, 2, 2]

    with pytest.raises(Exception, match="other settings"):
        run_dagger(DaggerSettings(**{**settings(world, out, 2).__dict__, "beta": 0.9}))
