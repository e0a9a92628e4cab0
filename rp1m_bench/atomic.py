"""Replacing a folder so that a kill at any moment leaves a whole one: the one mechanism behind
policy checkpoints, specialist checkpoints, collection shards, conversion and the dataset merge.

A new version is built in `staging(folder)` and swapped in with two renames (`swap_in`): folder →
folder.old, staging → folder; then folder.old is deleted. Killed between the renames, there is
no folder, only folder.old; `recover(folder)`, called before a folder is read or replaced, puts
it back. Killed while staging, the staging folder is a leftover that `recover` deletes.

A single file (a cache entry, a result JSON) is written under a temporary name and renamed into
place in one step (`write_file`; `write_json` for the project's JSON files): readers see the old
file or the new one, never half of one.
"""

from __future__ import annotations

import json
import os
import shutil
import uuid
from pathlib import Path
from typing import Any, Callable


def staging(folder: Path) -> Path:
    """Returns an empty path beside `folder` to build its next version in (leftovers removed)."""
    folder = Path(folder)
    tmp = folder.with_name(folder.name + ".tmp")
    shutil.rmtree(tmp, ignore_errors=True)
    return tmp


def _old(folder: Path) -> Path:
    return folder.with_name(folder.name + ".old")


def recover(folder: Path) -> None:
    """Completes what a killed swap left: the previous version back in place when only it remains,
    and no leftover staging or old folder beside a whole one."""
    folder = Path(folder)
    old = _old(folder)
    if old.exists() and not folder.exists():  # killed between the two renames
        os.replace(old, folder)
    shutil.rmtree(old, ignore_errors=True)
    shutil.rmtree(folder.with_name(folder.name + ".tmp"), ignore_errors=True)


def swap_in(built: Path, folder: Path, between=None) -> None:
    """Replaces `folder` (if any) with `built` in two renames, then deletes the old version.

    `between()` runs between the renames (tests use it to kill the process there)."""
    folder = Path(folder)
    old = _old(folder)
    shutil.rmtree(old, ignore_errors=True)
    if folder.exists():
        os.replace(folder, old)
    if between is not None:
        between()
    os.replace(built, folder)
    shutil.rmtree(old, ignore_errors=True)


def write_file(path: Path, write: Callable[[Path], None]) -> None:
    """Writes `path` atomically: `write(tmp)` fills a temporary file beside it (unique to this
    process and call), which one rename puts in place; a failed write leaves no temporary file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}-{uuid.uuid4().hex[:8]}.tmp")
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def write_text(path: Path, text: str) -> None:
    """Writes `text` to `path` atomically (a reader sees the old file or the new one, never half)."""
    write_file(path, lambda tmp: tmp.write_text(text))


def write_json(path: Path, data: Any) -> None:
    """Writes `data` as the project's JSON files are written (indent 1, a final newline), atomically."""
    write_text(path, json.dumps(data, indent=1) + "\n")
