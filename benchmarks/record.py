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
    """Returns the git commit (and whether the tree had uncommitted changes), the machine, the MuJoCo
    and dm-control releases that ran (they decide the physics), the date."""

    def git(*args: str) -> str | None:
        try:
            out = subprocess.run(["git", *args], cwd=REPO, capture_output=True, text=True, timeout=10)
            return out.stdout.strip() if out.returncode == 0 else None
        except (OSError, subprocess.SubprocessError):
            return None

    status = git("status", "--porcelain", "--untracked-files=no")
    cpuinfo = {}  # the first processor's fields; the family and model tell CPU kinds of one name apart
    if Path("/proc/cpuinfo").exists():
        for line in Path("/proc/cpuinfo").read_text().split("\n\n")[0].splitlines():
            key, _, value = line.partition(":")
            cpuinfo[key.strip()] = value.strip()
    cpu = cpuinfo.get("model name", platform.processor())
    kind = {f"cpu_{k.split()[-1]}": int(cpuinfo[k]) for k in ("cpu family", "model") if cpuinfo.get(k, "").isdigit()}
    return {
        "commit": git("rev-parse", "HEAD"),
        "dirty": bool(status) if status is not None else None,
        "machine": {"cpu": cpu, **kind, "cores": os.cpu_count(), "python": platform.python_version(),
                    "system": platform.platform()},
        "mujoco": package_version("mujoco"),
        "dm_control": package_version("dm_control"),
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
    }


def package_version(distribution: str) -> str | None:
    """Returns the installed release of a distribution (None: not installed)."""
    from importlib import metadata

    try:
        return metadata.version(distribution)
    except metadata.PackageNotFoundError:
        return None


def expert_cpu_seconds(root: Path, songs=None) -> float:
    """Returns the CPU seconds the song shards of a dataset's collection record (expert + simulation, per
    song; only `songs`' where given); shards an earlier request left beside them are not counted."""
    from rp1m_bench.dataset.collect import Request
    from rp1m_bench.dataset.load import collection_info

    shards = Path(root).with_name(Path(root).name + ".shards")
    request = collection_info(root).get("request")
    if request is None:  # no finished collection: every shard there
        marks = [json.loads(p.read_text()) for p in shards.glob("*/rp1m_shard.json")]
    else:
        named = Request.from_json(request)
        paths = [shards / named.shard_name(s) / "rp1m_shard.json" for s in request["songs"]]
        marks = [json.loads(p.read_text()) for p in paths if p.exists()]
    wanted = None if songs is None else set(songs)
    return sum(m["cpu_seconds"] for m in marks if wanted is None or m["song"] in wanted)
