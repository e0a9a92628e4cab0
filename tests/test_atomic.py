"""The one atomic folder swap: a kill at any moment leaves a whole folder, and `recover` finds it."""

import json

import pytest

from rp1m_bench.atomic import recover, staging, swap_in


def _version(folder, text):
    folder.mkdir()
    (folder / "data.txt").write_text(text)
    return folder


class Killed(BaseException):
    pass


def test_swap_replaces_the_folder_and_leaves_nothing_beside_it(tmp_path):
    target = _version(tmp_path / "ckpt", "v1")
    swap_in(_version(staging(target), "v2"), target)
    assert (target / "data.txt").read_text() == "v2"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ckpt"]


def test_a_kill_between_the_renames_is_recovered_to_the_previous_version(tmp_path):
    target = _version(tmp_path / "ckpt", "v1")

    def kill():
        raise Killed

    with pytest.raises(Killed):
        swap_in(_version(staging(target), "v2"), target, between=kill)
    assert not target.exists()
    recover(target)
    assert (target / "data.txt").read_text() == "v1"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ckpt"]


def test_a_kill_while_staging_leaves_the_folder_and_recover_clears_the_leftover(tmp_path):
    target = _version(tmp_path / "ckpt", "v1")
    _version(staging(target), "half")  # killed before the swap
    recover(target)
    assert (target / "data.txt").read_text() == "v1"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ckpt"]
    recover(tmp_path / "nothing")  # nothing to recover: no error, nothing made
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ckpt"]


def test_a_file_write_that_fails_keeps_the_old_file_and_leaves_nothing(tmp_path):
    from rp1m_bench.atomic import write_file

    path = tmp_path / "entry.json"
    write_file(path, lambda tmp: tmp.write_text("old"))

    def half(tmp):
        tmp.write_text("ha")
        raise Killed

    with pytest.raises(Killed):
        write_file(path, half)
    assert path.read_text() == "old" and sorted(p.name for p in tmp_path.iterdir()) == ["entry.json"]


def test_json_is_written_in_one_format_and_a_value_json_cannot_hold_keeps_the_old_one(tmp_path):
    from rp1m_bench.atomic import write_json

    path = tmp_path / "sub" / "state.json"
    write_json(path, {"rounds": [1]})
    assert path.read_text() == '{\n "rounds": [\n  1\n ]\n}\n'
    with pytest.raises(TypeError):
        write_json(path, {"rounds": object()})
    assert json.loads(path.read_text()) == {"rounds": [1]}
