"""Cache entries: published whole or not at all, and a second writer of the same entry is no error."""

import pytest

from localnav_ros.training.cache import publish_folder


def write_file(name):
    def write(staging):
        (staging / name).write_text(name)
    return write


def test_a_new_entry_appears_whole_and_leaves_no_staging_behind(tmp_path):
    out = publish_folder(tmp_path / "cache" / "base", write_file("weights"))
    assert (out / "weights").read_text() == "weights"
    assert [p.name for p in (tmp_path / "cache").iterdir()] == ["base"]


def test_a_writer_that_finds_the_entry_published_meanwhile_keeps_that_one(tmp_path):
    publish_folder(tmp_path / "base", write_file("first"))
    out = publish_folder(tmp_path / "base", write_file("second"))
    assert sorted(p.name for p in out.iterdir()) == ["first"]
    assert [p.name for p in tmp_path.iterdir()] == ["base"]


def test_a_failed_write_publishes_nothing(tmp_path):
    def fail(staging):
        (staging / "half").write_text("x")
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError, match="disk full"):
        publish_folder(tmp_path / "base", fail)
    assert list(tmp_path.iterdir()) == []
