"""The command line: JSON outputs users script against, and one clear error per bad input."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import write_midi

from rp1m_bench.cli import main


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_songs_ood_json_lists_twenty(capsys):
    code, out, _ = run(capsys, "songs", "--split", "ood", "--json")
    data = json.loads(out)
    assert code == 0 and len(data["songs"]) == 20 and not data["errors"]
    first = data["songs"][0]
    assert {"id", "duration_s", "notes", "key_range"} <= set(first)


def test_songs_table_for_a_subset(capsys):
    code, out, _ = run(capsys, "songs", "--songs", "robopianist:TwinkleTwinkleRousseau#0")
    assert code == 0 and "TwinkleTwinkleRousseau#0" in out and "9.8" in out


def test_eval_random_prints_per_song_json_with_floors(capsys):
    songs = ["robopianist:TwinkleTwinkleRousseau#0", "robopianist:CMajorScaleTwoHands#0"]
    code, out, _ = run(capsys, "eval", "--actor", "random", "--songs", *songs, "--json", "--workers", "1")
    report = json.loads(out)
    assert code == 0
    assert [s["song"] for s in report["songs"]] == songs
    for entry in report["songs"]:
        assert {"precision", "recall", "f1", "sustain_f1", "onset_f1"} <= set(entry)
    assert set(report["mean"]) >= {"f1", "precision", "recall", "sustain_f1"}
    assert list(report["floors"]) == ["none"]


def test_user_folder_batch_reports_bad_files_and_keeps_the_rest(tmp_path, capsys):
    write_midi(tmp_path / "good.mid", [(60 + i, 0.3 * i, 0.3 * i + 0.25) for i in range(10)])
    (tmp_path / "broken.mid").write_bytes(b"MThd\x00\x00\x00\x06\x00")
    code, out, err = run(capsys, "songs", "--midi-dir", str(tmp_path), "--json")
    data = json.loads(out)
    assert code == 1
    assert [s["id"] for s in data["songs"]] == ["midi:good#0"]
    assert "midi:broken" in err and "not a readable MIDI file" in err


@pytest.mark.parametrize(
    "argv, message",
    [
        (["eval", "--actor", "greedy", "--songs", "robopianist:TwinkleTwinkleRousseau#0"], "unknown actor 'greedy'"),
        (["songs", "--split", "train", "--subset", "13"], "nested sizes"),
        (["songs", "--songs", "music21:bach/nope#0"], "no score or MIDI file named 'bach/nope'"),
        (["songs", "--midi-dir", "/nonexistent/folder"], "is not a folder"),
        (["benchmark", "--policies", "dp-t", "--songs", "12", "--diffusion-inference", "ddim", "--no-collect"],
         "inference 'ddim': expected ddpm or ddim-N"),  # refused before any training, not at scoring
        (["benchmark", "--policies", "bc-mlp", "--songs", "12", "--set", "lr", "--no-collect"],
         "--set takes key=value, got 'lr'"),
        (["benchmark", "--policies", "bc-mlp", "--songs", "12", "--set", "=1", "--no-collect"],
         "--set takes key=value, got '=1'"),
    ],
)
def test_bad_input_exits_non_zero_with_one_message(capsys, argv, message):
    code, _, err = run(capsys, *argv)
    assert code != 0 and message in err
    assert "Traceback" not in err


@pytest.mark.parametrize("mode", ["ddpm", "ddim-10"])
def test_benchmark_acts_with_the_inference_asked_for(capsys, monkeypatch, mode):
    """`--diffusion-inference ddpm` reaches the grid as ddpm, not as the checkpoint's own mode."""
    from rp1m_bench import benchmark
    from rp1m_bench.errors import Rp1mError

    seen = []

    def grid(settings):
        seen.append(settings)
        raise Rp1mError("stop")

    monkeypatch.setattr(benchmark, "run_grid", grid)
    code, _, _ = run(capsys, "benchmark", "--policies", "dp-t", "--songs", "12", "--diffusion-inference", mode)
    assert code == 2 and seen[0].inference("dp-t") == mode and seen[0].inference("bc-mlp") is None


def test_benchmark_table_only_trains_and_collects_nothing(capsys, monkeypatch):
    from rp1m_bench import benchmark
    from rp1m_bench.errors import Rp1mError

    seen = []

    def grid(settings):
        seen.append(settings)
        raise Rp1mError("stop")

    monkeypatch.setattr(benchmark, "run_grid", grid)
    code, _, _ = run(capsys, "benchmark", "--policies", "bc-mlp", "--table-only")
    assert code == 2 and seen[0].policies == [] and not seen[0].collect


def test_console_script_is_installed():
    # CI=1: pyfluidsynth prints to stdout on import under CI; --json output must stay parseable.
    script = Path(sys.executable).parent / "rp1m-bench"
    out = subprocess.run(
        [str(script), "songs", "--songs", "robopianist:TwinkleTwinkleRousseau#0", "--json"],
        capture_output=True, text=True, check=True, env={**os.environ, "CI": "1"},
    )
    assert json.loads(out.stdout)["songs"][0]["steps"] == 197


def test_demo_runs_the_whole_pipeline(capsys, tmp_path, monkeypatch):
    """collect → train → evaluate (both splits, floors) → table → leaderboard, in a small world."""
    from conftest import make_world

    make_world(tmp_path / "world", monkeypatch, collect_songs=False)
    code, out, _ = run(capsys, "demo", "--out", str(tmp_path / "demo"), "--steps", "20", "--workers", "1")
    assert code == 0
    assert "train: 3 songs" in out and "ood: 1 songs" in out
    assert "2 episodes" in out and "| bc-mlp |" in out and "| none |" in out and "| random |" in out
    board = tmp_path / "demo" / "leaderboard"
    assert (board / "index.html").exists() and "bc-mlp" in (board / "README.md").read_text()
