"""core.jsonfile: the one atomic writer leaves the whole file or the old one, never a temporary."""

import json
import os

import pytest

from core.jsonfile import write_json, write_text


def test_write_json_writes_indented_sorted_json_and_nothing_else(tmp_path):
    path = tmp_path / "scene.json"
    write_json(str(path), {"b": 1, "a": [1.5, None]})
    assert os.listdir(tmp_path) == ["scene.json"]
    assert path.read_text() == json.dumps({"a": [1.5, None], "b": 1}, indent=1) + "\n"


def test_write_json_keeps_the_callers_key_order_when_asked(tmp_path):
    path = tmp_path / "result.json"
    write_json(str(path), {"b": 1, "a": 2}, sort_keys=False)
    assert list(json.loads(path.read_text())) == ["b", "a"]


def test_a_failed_write_keeps_the_old_file_and_leaves_no_temporary(tmp_path):
    path = tmp_path / "scene.json"
    path.write_text("old\n")
    with pytest.raises(TypeError):
        write_json(str(path), {"a": object()})  # not JSON: fails half way
    assert os.listdir(tmp_path) == ["scene.json"]
    assert path.read_text() == "old\n"


def test_write_text_replaces_the_file_whole(tmp_path):
    path = tmp_path / "summary.csv"
    path.write_text("old\n")
    write_text(str(path), "a,b\n1,2\n")
    assert os.listdir(tmp_path) == ["summary.csv"]
    assert path.read_text() == "a,b\n1,2\n"
