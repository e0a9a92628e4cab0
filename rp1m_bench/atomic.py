"""Replacing a folder so that a kill at any moment leaves a whole one: the one mechanism behind
policy checkpoints, specialist checkpoints and the dataset merge.

A new version is built in `staging(folder)` and swapped in with two renames (`swap_in`): folder →
folder.old, staging → folder; then folder.old is deleted. Killed between the renames, there is
no folder, only folder.old; `recover(folder)`, called before a folder is read or replaced, puts
it back. Killed while staging, the staging folder is a leftover that `recover` deletes.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path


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
