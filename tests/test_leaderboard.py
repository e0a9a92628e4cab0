"""Leaderboard: an honest submission verifies; each kind of tampering is rejected; the page renders."""

import copy
import dataclasses
import json
import re
import shutil
import subprocess
from pathlib import Path

import mujoco
import pytest
from conftest import make_world

from rp1m_bench.leaderboard import VerificationError, leaderboard_rows, make_submission, render, verify
from rp1m_bench.train import TrainSettings, train


@pytest.fixture(scope="module")
def world(tmp_path_factory):
    mp = pytest.MonkeyPatch()
    w = make_world(tmp_path_factory.mktemp("world"), mp)
    run = train(TrainSettings(policy="bc-mlp", songs=2, steps=20, out=w["base"] / "run", root=w["root"],
                              overrides={"hidden_dims": [32]}, batch_size=64, eval_songs=0,
                              wandb_mode="disabled", device="cpu", progress=False))
    w["checkpoint"] = run.out / "checkpoint"
    w["submission"] = make_submission(run.out, method="BC-MLP tiny", workers=1, progress=False)
    yield w
    mp.undo()


def write(tmp_path: Path, data: dict) -> Path:
    path = tmp_path / "submission.json"
    path.write_text(json.dumps(data))
    return path


def test_honest_submission_verifies(world, tmp_path):
    data = world["submission"]
    assert [s["song"] for s in data["results"]["in_distribution"]["songs"]] == ["midi:m0#0", "midi:m1#0"]
    assert [s["song"] for s in data["results"]["out_of_distribution"]["songs"]] == ["midi:m3#0"]
    assert data["training_songs"] == ["midi:m0#0", "midi:m1#0"] and len(data["checkpoint_sha256"]) == 64
    assert data["dataset"]["content_sha256"] is not None
    assert data["code_version"]["mujoco"] == mujoco.__version__  # the physics that scored it
    measured = verify(write(tmp_path, data), world["checkpoint"], workers=1, progress=False)
    assert measured["in_distribution"]["f1"] == pytest.approx(data["results"]["in_distribution"]["f1"], abs=1e-9)


def test_submit_refuses_what_the_schema_would_before_scoring(world, monkeypatch):
    from rp1m_bench.errors import Rp1mError
    from rp1m_bench.evaluation import submission

    def no_scoring(*args, **kwargs):
        raise AssertionError("scored a submission the schema refuses")

    monkeypatch.setattr(submission, "score_splits", no_scoring)
    with pytest.raises(Rp1mError, match="schema.json at method: .* is too long"):
        make_submission(world["checkpoint"].parent, method="x" * 101, workers=1, progress=False)


def _off(value: float, by: float) -> float:
    """Returns a score `by` away from value, inside [0, 1]."""
    return value + by if value + by <= 1.0 else value - by


def tampered(data: dict, edit) -> dict:
    out = copy.deepcopy(data)
    edit(out)
    return out


CASES = {
    "score": (lambda d: d["results"]["in_distribution"]["songs"][0].update(
        f1=_off(d["results"]["in_distribution"]["songs"][0]["f1"], 0.25)), "off by"),
    "mean": (lambda d: d["results"]["out_of_distribution"].update(
        f1=_off(d["results"]["out_of_distribution"]["f1"], 0.03)), "claimed mean f1"),
    "missing song": (lambda d: d["results"]["in_distribution"]["songs"].pop(1), "missing song midi:m1#0"),
    "schema": (lambda d: d.update(extra="field"), "schema violation"),
    "schema type": (lambda d: d["seeds"].update(train="zero"), "schema violation at seeds/train"),
    "ood overlap": (lambda d: d["training_songs"].append("midi:m3#0"), "overlap the out-of-distribution split"),
    "hash": (lambda d: d.update(checkpoint_sha256="0" * 64), "differs from the claimed"),
    "onset": (lambda d: d["results"]["out_of_distribution"].update(
        onset_f1=min(1.0, d["results"]["out_of_distribution"]["onset_f1"] + 0.05)), "claimed mean onset_f1"),
    "onset per song": (lambda d: d["results"]["in_distribution"]["songs"][0].update(
        onset_f1=0.0 if d["results"]["in_distribution"]["songs"][0]["onset_f1"] > 0.5 else 1.0),
        "claimed onset_f1 of"),
    "policy": (lambda d: d.update(policy="dp-t"), "policy: the submission says \"dp-t\""),
    "fewer songs": (lambda d: d.update(training_songs=["midi:m0#0"]), "training_songs: the submission says"),
    "config": (lambda d: d["config"].update(hidden_dims=[512, 512, 512]), "config: the submission says"),
    "train seed": (lambda d: d["seeds"].update(train=7), "seeds/train"),
    "dataset": (lambda d: d["dataset"].update(id="rp1m@000000000000"), "dataset/id"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_tampering_is_rejected_with_its_reason(world, tmp_path, case):
    edit, reason = CASES[case]
    with pytest.raises(VerificationError, match=reason):
        verify(write(tmp_path, tampered(world["submission"], edit)), world["checkpoint"], workers=1, progress=False)


def test_checkpoint_that_is_not_safetensors_or_was_changed_is_rejected(world, tmp_path):
    path = write(tmp_path, world["submission"])
    fake = tmp_path / "fake"
    shutil.copytree(world["checkpoint"], fake)
    (fake / "model.safetensors").write_bytes(b"\x80\x04pickle-not-safetensors")
    with pytest.raises(VerificationError, match="not a safetensors file"):
        verify(path, fake, workers=1, progress=False)
    (fake / "model.safetensors").unlink()
    with pytest.raises(VerificationError, match="only safetensors checkpoints are accepted"):
        verify(path, fake, workers=1, progress=False)
    changed = tmp_path / "changed"
    shutil.copytree(world["checkpoint"], changed)
    meta = json.loads((changed / "policy.json").read_text())
    meta["action_normalizer"]["max"][0] += 0.5
    (changed / "policy.json").write_text(json.dumps(meta))
    with pytest.raises(VerificationError, match="sha256"):
        verify(path, changed, workers=1, progress=False)


def test_reading_a_submission_runs_nothing(world, tmp_path):
    marker = tmp_path / "ran"
    data = tampered(world["submission"], lambda d: d.update(method=f"__import__('os').system('touch {marker}')"))
    verify(write(tmp_path, data), world["checkpoint"], workers=1, progress=False)  # only the name changed
    assert not marker.exists()


def _chromium() -> str | None:
    return shutil.which("chromium") or shutil.which("chromium-browser") or shutil.which("google-chrome")


def publish(board: Path, name: str, data: dict, measured: dict | None = None) -> Path:
    """Writes a submission and a verification record of it (measured: its own claims by default)."""
    from rp1m_bench.evaluation.submission import file_sha256, verification_record

    (board / "submissions").mkdir(parents=True, exist_ok=True)
    (board / "verified").mkdir(parents=True, exist_ok=True)
    path = board / "submissions" / f"{name}.json"
    path.write_text(json.dumps(data))
    record = verification_record(data, file_sha256(path), measured or data["results"], by="test")
    (board / "verified" / f"{name}.json").write_text(json.dumps(record))
    return path


def test_render_builds_a_sortable_page_in_a_real_browser(world, tmp_path):
    board = tmp_path / "leaderboard"
    for i, f1 in enumerate((0.2, 0.6, 0.4)):
        data = tampered(world["submission"], lambda d: d.update(method=f"method {i}"))
        data["results"]["out_of_distribution"]["f1"] = f1
        data["results"]["in_distribution"]["f1"] = 1 - f1
        publish(board, f"s{i}", data)
    paths = render(board)
    readme = paths[0].read_text()
    assert readme.index("method 1") < readme.index("method 2") < readme.index("method 0")  # by OOD F1
    assert paths[2].stat().st_size > 1000
    browser = _chromium()
    if browser is None:
        pytest.fail("no chromium: scripts/bootstrap.sh installs Debian's chromium for this test")
    flags = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
             "--disable-component-update", "--disable-sync", "--no-first-run", f"--user-data-dir={tmp_path / 'profile'}"]
    for key, expected in (("ood_f1", ["method 1", "method 2", "method 0"]),
                          ("id_f1", ["method 0", "method 2", "method 1"])):
        dom = subprocess.run([browser, *flags, "--dump-dom", f"file://{board / 'index.html'}#sort={key}"],
                             capture_output=True, text=True, timeout=120).stdout
        assert f'data-sorted-by="{key}"' in dom, dom[-500:]  # the page's script ran in the browser
        body = dom.split("<tbody>")[1].split("</tbody>")[0]
        order = [m for m in (f"method {i}" for i in range(3)) if m in body]
        assert sorted(order, key=body.index) == expected


def test_grid_writes_the_table_and_does_not_redo_finished_cells(world, tmp_path, monkeypatch):
    from rp1m_bench import benchmark
    from rp1m_bench.errors import Rp1mError

    (tmp_path / ".git").mkdir()  # a checkout: the results record its paths relative to it
    settings = benchmark.GridSettings(policies=["bc-mlp"], songs=[2, 3], steps=3, root=world["root"], runs=tmp_path / "runs",
                                 results=tmp_path / "results", batch_size=16, workers=1, progress=False)
    out = benchmark.run_grid(settings)
    rows = out["rows"]
    assert {(r["policy"], r["songs"], r["split"]) for r in rows} >= {
        ("bc-mlp", 2, "id"), ("bc-mlp", 3, "ood"), ("none", None, "id"), ("random", None, "ood")}
    table = (tmp_path / "results" / "table.md").read_text()
    assert "| bc-mlp |" in table and "| none |" in table and "- bc-mlp: 3 steps, batch 16" in table
    assert (tmp_path / "results" / "f1_vs_songs.png").stat().st_size > 1000
    cell = json.loads((tmp_path / "results" / "cells" / "bc-mlp-2-s0.json").read_text())
    assert "results" not in cell  # its scores are its submission's, stored once
    assert cell["submission"]["results"]["in_distribution"]["f1"] == next(
        r["f1"] for r in rows if (r["policy"], r["songs"], r["split"]) == ("bc-mlp", 2, "id"))
    # the cell's submission verifies against its checkpoint
    verify(tmp_path / "results" / "submissions" / "bc-mlp-2-s0.json", tmp_path / cell["checkpoint"], workers=1,
           progress=False)
    # ... and the results name no machine's folders: paths are relative to the checkout holding them
    assert cell["checkpoint"] == "runs/bc-mlp-2-s0/checkpoint"
    assert json.loads((tmp_path / "results" / "verified" / "bc-mlp-2-s0.json").read_text())["by"] == \
        "rp1m-bench benchmark (results)"
    assert json.loads((tmp_path / "results" / "floors.json").read_text())["source"] == "results/cells"
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)  # the recorded checkpoint resolves against the checkout, not the working directory

    def no_training(*args, **kwargs):
        raise AssertionError("a finished cell was trained again")

    monkeypatch.setattr(benchmark, "train", no_training)  # the name run_cell calls
    again = benchmark.run_grid(settings)
    assert again["rows"] == rows
    (tmp_path / "results" / "table.md").unlink()  # `benchmark --table-only`: no policy to train, the folder's cells
    assert benchmark.run_grid(dataclasses.replace(settings, policies=[], collect=False))["rows"] == rows
    assert (tmp_path / "results" / "table.md").read_text() == table
    # method names say how the data was collected; an older cell without it gets it, scores untouched
    method = cell["submission"]["method"]
    assert method == benchmark.method_name("bc-mlp", 2, 0, out["dataset"]) and "rollout" in method, method
    path = tmp_path / "results" / "cells" / "bc-mlp-2-s0.json"
    path.write_text(json.dumps({**cell, "submission": {**cell["submission"], "method": "bc-mlp (2 songs, seed 0)"}}))
    assert benchmark.run_grid(settings)["rows"] == rows
    assert json.loads(path.read_text()) == cell
    # a cell or floor scored under another MuJoCo release is scored again from its checkpoint, not trained again
    older = {**cell["submission"], "code_version": {k: v for k, v in cell["submission"]["code_version"].items()
                                                    if k != "mujoco"}, "created": "2026-01-01T00:00:00+00:00"}
    path.write_text(json.dumps({**cell, "submission": older}))
    floor = tmp_path / "results" / "cells" / "none-s0.json"
    floor.write_text(json.dumps({k: v for k, v in json.loads(floor.read_text()).items() if k != "code_version"}))
    assert benchmark.run_grid(settings)["rows"] == rows
    rescored = json.loads(path.read_text())
    assert {k: v for k, v in rescored.items() if k != "submission"} == {k: v for k, v in cell.items() if k != "submission"}
    assert rescored["submission"]["code_version"]["mujoco"] == mujoco.__version__
    assert rescored["submission"]["created"] != older["created"]
    assert rescored["submission"]["checkpoint_sha256"] == cell["submission"]["checkpoint_sha256"]
    assert json.loads(floor.read_text())["code_version"]["mujoco"] == mujoco.__version__
    table = (tmp_path / "results" / "table.md").read_text()
    assert f"Scored under MuJoCo {mujoco.__version__} (collected under {mujoco.__version__})." in table
    cell = rescored
    # ... and trained again where its checkpoint is gone; one of another budget is left out of the table and named
    path.write_text(json.dumps({**cell, "submission": older, "checkpoint": str(tmp_path / "gone")}))
    with pytest.raises(AssertionError, match="trained again"):
        benchmark.run_grid(settings)
    path.write_text(json.dumps(cell))
    other_budget = tmp_path / "results" / "cells" / "bc-mlp-3-s7.json"
    other_budget.write_text(json.dumps({**cell, "seed": 7, "grid": {**cell["grid"], "steps": 99}, "submission": older,
                                        "checkpoint": str(tmp_path / "gone")}))
    assert benchmark.run_grid(settings)["rows"] == rows
    assert "Left out: bc-mlp-3-s7.json (scored under another MuJoCo release" in (tmp_path / "results" / "table.md").read_text()
    other_budget.unlink()
    # a finished cell of another dataset is neither reused nor mixed into this dataset's table: compared by
    # its data's values where it recorded their hash (files another pyarrow wrote are the same data) ...
    recorded = cell["submission"]["dataset"]
    assert recorded["data_sha256"] == out["dataset"]["data_sha256"] is not None
    def with_dataset(**hashes):
        path.write_text(json.dumps({**cell, "submission": {**cell["submission"], "dataset": hashes}}))

    with_dataset(**{**recorded, "content_sha256": "f" * 64})
    assert benchmark.run_grid(settings)["rows"] == rows
    with_dataset(**{**recorded, "data_sha256": "e" * 64})
    with pytest.raises(Rp1mError, match=r"bc-mlp-2-s0.json was trained on dataset data_sha256 eeeeeeeeeeee, but .* holds"):
        benchmark.run_grid(settings)
    # ... else by its files' hash
    with_dataset(id=recorded["id"], content_sha256="f" * 64)
    with pytest.raises(Rp1mError, match=r"trained on dataset content_sha256 ffffffffffff, but .* holds"):
        benchmark.run_grid(settings)


def test_grid_budgets_per_policy_from_one_file(world, tmp_path):
    """One budgets file sets each policy's steps, batch and seeds; the floors cover every seed."""
    from rp1m_bench import benchmark
    from rp1m_bench.errors import Rp1mError

    path = tmp_path / "budgets.yaml"
    path.write_text("bc-mlp: {steps: 2, batch_size: 8, seeds: [0, 1], overrides: {hidden_dims: [16]}}\n")
    settings = benchmark.GridSettings(policies=["bc-mlp"], songs=[2], steps=999, root=world["root"], runs=tmp_path / "runs",
                                 results=tmp_path / "results", workers=1, progress=False,
                                 budgets=benchmark.load_budgets(path))
    rows = benchmark.run_grid(settings)["rows"]
    cells = tmp_path / "results" / "cells"
    for seed in (0, 1):
        cell = json.loads((cells / f"bc-mlp-2-s{seed}.json").read_text())
        assert cell["grid"] == {"steps": 2, "batch_size": 8, "inference": None, "overrides": {"hidden_dims": [16]}}
        assert (cells / f"none-s{seed}.json").exists() and (cells / f"random-s{seed}.json").exists()
    assert {r["seeds"] for r in rows if r["policy"] in ("bc-mlp", "none", "random")} == {2}
    one_seed = benchmark.GridSettings(policies=["bc-mlp"], songs=[2], steps=2, batch_size=8, root=world["root"],
                                 runs=tmp_path / "runs", results=tmp_path / "results", workers=1, progress=False,
                                 overrides={"hidden_dims": [16]})
    again = benchmark.run_grid(one_seed)["rows"]  # seed 0 only, a finished cell: the table still has both floors
    assert {r["seeds"] for r in again if r["policy"] in ("none", "random")} == {2}
    for text, problem in (("bc-mlp: {step: 2}", "unknown budget keys ['step']"), ("dp-x: {steps: 2}", "unknown policy 'dp-x'"),
                          ("[1, 2]", "expected a mapping"), ("bet: {seeds: 3}", "bet: bad seeds 3"),
                          ("bc-mlp: {overrides: {goal_windw: 12}}", "bc-mlp: unknown bc-mlp config keys ['goal_windw']"),
                          ("dp-t: {overrides: {goal_window: -1}}", "dp-t: goal_window must be 0")):
        path.write_text(text)
        with pytest.raises(Rp1mError, match=re.escape(problem)):
            benchmark.load_budgets(path)


@pytest.mark.parametrize("path", sorted((Path(__file__).parents[1] / "configs").glob("grid_*.yaml")),
                         ids=lambda p: p.name)
def test_the_committed_budgets_files_load(path):
    from rp1m_bench import benchmark

    assert benchmark.load_budgets(path)


def test_the_tables_budget_lines_say_which_song_counts_have_how_many_seeds():
    from rp1m_bench.benchmark import markdown

    def row(songs, seeds, policy="bc-mlp", steps=30000):
        return {"policy": policy, "songs": songs, "split": "id", "f1": 0.5, "onset_f1": 0.3, "seeds": seeds, "steps": steps,
                "batch_size": None, "inference": None, "paper_f1": None}

    rows = [row(12, 2), row(25, 1), row(150, 2), row(12, 1, "bet", 2000), row(12, 1, "dp-t", 2000), row(25, 1, "dp-t", 600)]
    table = markdown(rows, None, {})
    assert "(collected under a MuJoCo release it did not record)" in table  # no recorded collection release: say so, guess nothing
    budgets = table.split("Training budgets:")[1].split("## ")[0]
    assert ("- bc-mlp: 30000 steps, batch per config, 2 seed(s) at 12, 150 songs; "
            "30000 steps, batch per config, 1 seed(s) at 25 songs\n") in budgets
    assert "- bet: 2000 steps, batch per config, 1 seed(s)\n" in budgets and budgets.count("bc-mlp") == 1
    assert "- dp-t: 2000 steps, batch per config, 1 seed(s) at 12 songs; 600 steps, batch per config, 1 seed(s) at 25 songs" in budgets


def test_grid_from_scratch_collects_what_it_needs(world, tmp_path):
    from rp1m_bench import benchmark
    from rp1m_bench.dataset import episodes_table

    settings = benchmark.GridSettings(policies=["bc-mlp"], songs=[2], steps=2, root=tmp_path / "rp1m", rollouts=1,
                                 runs=tmp_path / "runs", results=tmp_path / "results", batch_size=8, workers=1,
                                 progress=False)
    benchmark.run_grid(settings)
    assert sorted(episodes_table(tmp_path / "rp1m")["song_id"]) == ["midi:m0#0", "midi:m1#0"]
    assert (tmp_path / "results" / "table.md").exists()


def test_claims_come_from_the_checkpoint_and_the_seed_from_the_benchmark(world, tmp_path):
    """A checkpoint trained on an OOD song, submitted with that song left off its list, is rejected;
    listed, it is rejected as leakage. The submission's eval seed does not change what is measured."""
    from rp1m_bench.evaluation.submission import EVAL_SEED, checkpoint_sha256

    leaky = tmp_path / "leaky"
    shutil.copytree(world["checkpoint"], leaky)
    meta = json.loads((leaky / "policy.json").read_text())
    meta["training_songs"].append("midi:m3#0")  # the OOD song
    (leaky / "policy.json").write_text(json.dumps(meta))
    data = tampered(world["submission"], lambda d: d.update(checkpoint_sha256=checkpoint_sha256(leaky)))
    with pytest.raises(VerificationError, match="training_songs: the submission says"):
        verify(write(tmp_path, data), leaky, workers=1, progress=False)
    data["training_songs"] = meta["training_songs"]
    with pytest.raises(VerificationError, match="overlap the out-of-distribution split"):
        verify(write(tmp_path, data), leaky, workers=1, progress=False)
    other_seed = tampered(world["submission"], lambda d: d["seeds"].update(eval=EVAL_SEED + 5))
    measured = verify(write(tmp_path, other_seed), world["checkpoint"], workers=1, progress=False)
    assert measured == verify(write(tmp_path, world["submission"]), world["checkpoint"], workers=1, progress=False)


HOSTILE = ["<!--<script>", "</script><script>document.title='owned'</script>", "a | b || c", "two\nlines\r\nhere"]


def test_any_method_name_renders_as_text(world, tmp_path):
    board = tmp_path / "leaderboard"
    for i, name in enumerate(HOSTILE):
        publish(board, f"s{i}", tampered(world["submission"], lambda d: d.update(method=name)))
    readme, page, _ = render(board)
    table = readme.read_text().split("## ")[0]  # the leaderboard's table, before the other sections
    lines = [line for line in table.splitlines() if line.startswith("| ")][1:]  # the data rows
    from rp1m_bench.leaderboard.render import COLUMNS

    assert len(lines) == len(HOSTILE)
    for line in lines:
        assert len(re.split(r"(?<!\\)\|", line)) == len(COLUMNS) + 2  # one cell per column: no pipe leaked
    text = readme.read_text()
    assert "<script" not in text and "<!--" not in text and "&lt;!--&lt;script&gt;" in text
    html_text = page.read_text()
    data = html_text.split('<script id="data" type="application/json">')[1].split("</script>")[0]
    assert "<" not in data and sorted(r["method"] for r in json.loads(data)) == sorted(HOSTILE)
    browser = _chromium()
    if browser is None:
        pytest.fail("no chromium: scripts/bootstrap.sh installs Debian's chromium for this test")
    flags = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
             "--disable-component-update", "--disable-sync", "--no-first-run", f"--user-data-dir={tmp_path / 'profile'}"]
    dom = subprocess.run([browser, *flags, "--dump-dom", f"file://{page}"], capture_output=True, text=True,
                         timeout=120).stdout
    assert 'data-sorted-by="ood_f1"' in dom and "owned" not in dom.split("<body")[0]  # the page's own script ran, no other
    body = dom.split("<tbody>")[1].split("</tbody>")[0]
    assert "&lt;!--&lt;script&gt;" in body and "&lt;/script&gt;&lt;script&gt;" in body and "a | b || c" in body


def test_the_page_shows_what_was_measured_not_what_was_claimed(world, tmp_path):
    """A row's numbers come from its verification record; a submission without a record of its
    exact bytes at the evaluation seed (never verified, edited after verification, or measured at
    another seed) is listed without scores, with the reason; the
    paper's Table 2 and the floors are reference rows, marked as such."""
    board = tmp_path / "leaderboard"
    honest = world["submission"]
    claimed = tampered(honest, lambda d: d["results"]["out_of_distribution"].update(f1=0.99))
    path = publish(board, "measured", claimed, measured=honest["results"])  # the record measured less
    (board / "submissions" / "never.json").write_text(json.dumps(tampered(honest, lambda d: d.update(method="never verified"))))
    edited = publish(board, "edited", tampered(honest, lambda d: d.update(method="edited later")))
    edited.write_text(json.dumps(tampered(honest, lambda d: d.update(method="edited later", inference="ddpm"))))
    publish(board, "seed1", tampered(honest, lambda d: d.update(method="other seed")))
    record = board / "verified" / "seed1.json"
    record.write_text(json.dumps({**json.loads(record.read_text()), "eval_seed": 1}))
    (board / "floors.json").write_text(json.dumps({"source": "test", "actors": {"none": {"id": 0.05, "ood": 0.02}}}))
    readme, page, _ = render(board)
    text = readme.read_text()
    table = text.split("## ")[0]
    ood = f"{honest['results']['out_of_distribution']['f1']:.3f}"
    assert ood in table and "0.990" not in text and path.name in json.dumps(json.loads(
        page.read_text().split('type="application/json">')[1].split("</script>")[0]))
    unverified = text.split("## Not verified")[1].split("## ")[0]
    assert "never verified" in unverified and "edited later" in unverified and "never verified" not in table
    assert "other seed" in unverified and "measured at seed 1" in unverified and "other seed" not in table
    assert "the record of other bytes" in unverified and "no record of this file" in unverified
    assert "BC-MLP (paper) | ID | 0.529" in text and "as reported, not re-measured" in text and "| none | 0.050 | 0.020 |" in text
    assert "evaluation seed 0" in text and "--records leaderboard/verified" in text
    assert f"| {mujoco.__version__} |" in table  # the physics that scored each row
    assert f"| data {honest['dataset']['data_sha256'][:8]} |" in table  # what it trained on
    assert f'"dataset": "data {honest["dataset"]["data_sha256"][:8]}"' in page.read_text()  # and on the page
    record = board / "verified" / "measured.json"  # a record from before the release was recorded
    old = json.loads(record.read_text())
    record.write_text(json.dumps({**old, "code_version": {k: v for k, v in old["code_version"].items() if k != "mujoco"}}))
    assert "| ≤ 4.0.1 |" in render(board)[0].read_text().split("## ")[0]


def test_a_row_names_its_dataset_by_the_values_hash_else_the_files():
    from rp1m_bench.leaderboard.render import dataset_label

    values, files = "3b0c05ac" + "0" * 56, "fe4e1458" + "1" * 56
    assert dataset_label({"id": "rp1m@x", "content_sha256": files, "data_sha256": values}) == "data 3b0c05ac"
    assert dataset_label({"id": "rp1m@x", "content_sha256": files}) == "files fe4e1458"
    assert dataset_label({"id": "rp1m@x", "content_sha256": files, "data_sha256": None}) == "files fe4e1458"
    assert dataset_label({"id": "rp1m@x", "content_sha256": None}) == "-"


def test_verify_writes_the_record_the_page_shows(world, tmp_path):
    from rp1m_bench.evaluation.submission import file_sha256

    board = tmp_path / "leaderboard"
    (board / "submissions").mkdir(parents=True)
    path = board / "submissions" / "tiny.json"
    path.write_text(json.dumps(world["submission"]))
    measured = verify(path, world["checkpoint"], workers=1, progress=False, records=board / "verified")
    record = json.loads((board / "verified" / "tiny.json").read_text())
    assert record["submission_sha256"] == file_sha256(path) and record["results"] == measured
    assert record["checkpoint_sha256"] == world["submission"]["checkpoint_sha256"] and record["eval_seed"] == 0
    assert record["code_version"]["mujoco"] == mujoco.__version__
    rows, unverified = leaderboard_rows(board)
    assert [r["file"] for r in rows] == ["tiny.json"] and not unverified


def test_the_papers_table_2_is_one_table_for_the_grid_and_the_page():
    from rp1m_bench.evaluation.paper import PAPER_TABLE_2, paper_f1

    assert paper_f1("dp-u", 12, "id") == 0.539 and paper_f1("dp-t", 150, "ood") == 0.316
    assert paper_f1("bc-mlp", 100, "id") == 0.193 and paper_f1("bet", 25, "ood") == 0.110
    assert paper_f1("bc-mlp", 13, "id") is None and paper_f1("none", 12, "id") is None
    from policies import REGISTRY

    assert sorted(PAPER_TABLE_2) == sorted(REGISTRY)


def test_import_copies_a_grids_cells_with_their_records_or_refuses(world, tmp_path):
    """`leaderboard import` puts a grid's cells on the board under the recipe's tag, each with the
    record of its exact bytes; a cell edited after the grid scored it, measured at another seed,
    misnamed, not in the grid's table, or already on the board, is refused before anything is copied."""
    from rp1m_bench.leaderboard import import_grid

    grid, board = tmp_path / "grid", tmp_path / "leaderboard"

    def cell(data: dict, name: str | None = None, **record) -> Path:
        name = name or f"{data['policy']}-{len(data['training_songs'])}-s{data['seeds']['train']}"
        (grid / "cells").mkdir(parents=True, exist_ok=True)
        (grid / "cells" / f"{name}.json").write_text("{}")
        path = publish(grid, name, data)
        if record:
            rec = json.loads((grid / "verified" / f"{name}.json").read_text())
            (grid / "verified" / f"{name}.json").write_text(json.dumps({**rec, **record}))
        return path

    def seed(n):
        return lambda d: d["seeds"].update(train=n)

    cell(world["submission"])
    cell(tampered(world["submission"], seed(1)))
    (grid / "floors.json").write_text(json.dumps({"source": "test", "actors": {}}))
    paths = import_grid(grid, board, "dart-k8")
    assert [p.name for p in paths] == ["bc-mlp-2-dart-k8-s0.json", "bc-mlp-2-dart-k8-s1.json"]
    assert (board / "verified" / "bc-mlp-2-dart-k8-s1.json").read_bytes() == (grid / "verified" / "bc-mlp-2-s1.json").read_bytes()
    assert (board / "floors.json").exists()
    rows, unverified = leaderboard_rows(board)
    assert len(rows) == 2 and not unverified
    cell(tampered(world["submission"], seed(1)), by="rp1m-bench benchmark (./grid)")  # the same measurement, reworded
    assert import_grid(grid, board, "dart-k8") == paths  # nothing changes
    first = tampered(world["submission"], lambda d: d.update(training_songs=d["training_songs"][:1]))
    seed_1 = tampered(world["submission"], seed(1))

    def grid_again():  # the two imported cells and a new one that sorts before them
        shutil.rmtree(grid)
        for data in (world["submission"], seed_1, first):
            cell(data)

    refusals = [  # (what goes wrong, the tag, the reason given)
        (lambda: (grid / "submissions" / "bc-mlp-2-s1.json").write_text(json.dumps({**seed_1, "method": "edited"})),
         "dart-k8", r"does not verify bc-mlp-2-s1.json: the record of other bytes"),
        (lambda: cell(seed_1, eval_seed=1), "dart-k8", r"measured at seed 1, not the benchmark's 0"),
        (lambda: cell({**seed_1, "method": "other recipe"}), "dart-k8", r"bc-mlp-2-dart-k8-s1.json: already on the board and different"),
        (lambda: cell(seed_1, name="bc-mlp-2-s7"), "dart-k8", r"on 2 songs, seed 1 is named bc-mlp-2-s1.json"),
        (lambda: (grid / "cells" / "bc-mlp-2-s1.json").unlink(), "dart-k8", r"not a cell of this grid's table"),
        (lambda: None, "k9", r"bc-mlp-2-s0.json: already on the board as submissions/bc-mlp-2-dart-k8-s0.json"),
    ]
    for edit, tag, problem in refusals:
        grid_again()
        edit()
        with pytest.raises(VerificationError, match=problem):
            import_grid(grid, board, tag)
        assert sorted(p.name for p in (board / "submissions").glob("*.json")) == [p.name for p in paths]
    grid_again()
    assert import_grid(grid, board, "dart-k8")[0].name == "bc-mlp-1-dart-k8-s0.json"
    for bad in ("K 8", "dart-", "-k8", "a..b"):
        with pytest.raises(VerificationError, match=f"tag '{re.escape(bad)}'"):
            import_grid(grid, board, bad)


@pytest.mark.parametrize("mode", ["ddpm", "ddim-10", "ddim-1", "ddim-0", "ddim-01", "ddim", "DDPM", "ddim-10x",
                                  "ddpm\n"])
def test_the_schema_admits_the_inference_modes_the_evaluator_does(mode):
    from rp1m_bench.errors import Rp1mError
    from rp1m_bench.evaluation import check_inference
    from rp1m_bench.evaluation.submission import schema_path

    pattern = json.loads(schema_path().read_text())["properties"]["inference"]["pattern"]
    try:
        check_inference(mode)
        evaluator_admits = True
    except Rp1mError:
        evaluator_admits = False
    assert bool(re.search(pattern, mode)) == evaluator_admits
