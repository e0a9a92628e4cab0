"""What every benchmark result carries: the code commit, the machine and the date; and the expert
CPU time a collection recorded."""

from __future__ import annotations

import datetime
import json
import os
import platform
import subprocess
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def provenance() -> dict:
    """Returns the git commit (and whether the tree had uncommitted changes), the machine, the date."""

    def git(*args: str) -> str | None:
        try:
            out = subprocess.run(["git", *args], cwd=REPO, capture_output=True, text=True, timeout=10)
            return out.stdout.strip() if out.returncode == 0 else None
        except (OSError, subprocess.SubprocessError):
            return None

    status = git("status", "--porcelain", "--untracked-files=no")
    cpu = next((line.split(":", 1)[1].strip() for line in Path("/proc/cpuinfo").read_text().splitlines()
                if line.startswith("model name")), platform.processor()) if Path("/proc/cpuinfo").exists() else platform.processor()
    return {
        "commit": git("rev-parse", "HEAD"),
        "dirty": bool(status) if status is not None else None,
        "machine": {"cpu": cpu, "cores": os.cpu_count(), "python": platform.python_version(),
                    "system": platform.platform()},
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
    }


def expert_cpu_seconds(root: Path) -> float:
    """Returns the CPU seconds a collection's song shards record (expert + simulation, per song)."""
    shards = Path(root).with_name(Path(root).name + ".shards")
    return sum(json.loads(p.read_text())["cpu_seconds"] for p in shards.glob("*/rp1m_shard.json"))
