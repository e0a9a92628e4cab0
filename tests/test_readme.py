"""The README, tried as a newcomer would, in order: `make demo`'s command, then every Python
snippet, each in a fresh interpreter (as pasted into a REPL), offline, in the folder the demo ran in.

The demo and the collection run in the small benchmark world (`conftest.make_world`: a three-song
pool of short MIDI melodies), so the song counts in the README's commands are scaled to it."""

import os
import re
import subprocess
import sys
from pathlib import Path

README = Path(__file__).parents[1] / "README.md"


def python_blocks(text: str) -> list[str]:
    return re.findall(r"```python\n(.*?)```", text, re.S)


def first_collect_command(text: str) -> list[str]:
    """The dataset section's first command (the first `rp1m-bench collect` line of the README)."""
    line = next(ln for ln in text.splitlines() if ln.startswith("rp1m-bench collect "))
    return line.split("#")[0].split()


def test_readme_demo_then_each_python_snippet_in_order_works_offline(tmp_path, monkeypatch):
    from conftest import make_world

    make_world(tmp_path / "world", monkeypatch, collect_songs=False)
    text = README.read_text()
    user = tmp_path / "user"
    user.mkdir()
    env = {**os.environ, "HF_LEROBOT_HOME": str(tmp_path / "hf"), "HF_HUB_OFFLINE": "1", "CI": "1"}
    bin_dir = Path(sys.executable).parent

    def run(argv: list[str]) -> str:
        done = subprocess.run(argv, cwd=user, env=env, capture_output=True, text=True)
        assert done.returncode == 0, f"{argv[:3]} failed:\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}"
        return done.stdout

    assert ".venv/bin/rp1m-bench demo" in (README.parent / "Makefile").read_text()  # what `make demo` runs
    run([str(bin_dir / "rp1m-bench"), "demo", "--steps", "20", "--workers", "1"])
    assert (user / "runs" / "demo" / "rp1m" / "meta" / "info.json").exists()

    blocks = python_blocks(text)
    assert len(blocks) == 2, "a new README snippet: add it to this walk-through"
    run([sys.executable, "-c", blocks[0]])  # "From Python": gymnasium, dm_env, vector env, evaluate

    collect = first_collect_command(text)
    assert collect[:4] == ["rp1m-bench", "collect", "--songs", "12"]
    run([str(bin_dir / "rp1m-bench"), *collect[1:3], "2", *collect[4:], "--workers", "1"])
    # The dataset snippet: LeRobotDataset("rp1m") (what collect wrote) and the demo's dataset.
    out = run([sys.executable, "-c", blocks[1] + "\nprint('episodes', ds.meta.total_episodes, len(episodes_table()))"])
    assert out.split("episodes")[-1].split() == ["2", "4"]  # the demo's 2 episodes; collect's 2 songs x 2
    assert "LeRobotDataset(\"rp1m\")" in blocks[1] and 'root="runs/demo/rp1m"' in blocks[1]
