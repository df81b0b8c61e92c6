"""``python -m dipe data splits --download``: checksums, trust on first use, the lock file and the
Cityscapes conversion -- all through file:// URLs (no network)."""

from __future__ import annotations

import hashlib

import pytest

from dipe.data import DataError
from dipe.data import download as dl
from dipe.data.download import SPLIT_DOWNLOADS, SplitFile, convert_cityscapes_list, download_splits, read_lock


@pytest.fixture()
def published(tmp_path):
    """A fake 'remote' folder with two lists and one Cityscapes list in the authors' format."""
    remote = tmp_path / "remote"
    remote.mkdir()
    (remote / "train_files.txt").write_text("2011_09_26/2011_09_26_drive_0001_sync 1 l\n")
    (remote / "test_files.txt").write_text("2011_09_26/2011_09_26_drive_0001_sync 0000000002 l\n")
    (remote / "cs_val.txt").write_text("test/berlin 000000000019 l\ntest/bonn 000123000019 l\n")
    return remote


def sha(path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def table(remote, pinned: dict | None = None) -> list[SplitFile]:
    pinned = pinned or {}
    return [
        SplitFile("m/eigen_zhou/train_files.txt", (remote / "train_files.txt").as_uri(),
                  pinned.get("train"), "splits", "eigen_zhou/train_files.txt", "eigen_zhou"),
        SplitFile("m/eigen/test_files.txt", (remote / "test_files.txt").as_uri(),
                  pinned.get("test"), "splits", "eigen/test_files.txt", "eigen"),
        SplitFile("d/cityscapes/val_files.txt", (remote / "cs_val.txt").as_uri(), pinned.get("cs"),
                  "splits", "cityscapes/val_files.txt", "cityscapes", convert_cityscapes_list),
    ]


def folders(root):
    return lambda name: root / name


def test_unpinned_files_are_refused_without_trust_on_first_use(tmp_path, published):
    data = tmp_path / "data"
    with pytest.raises(DataError, match=r"(?s)refused 3 file\(s\).*m/eigen_zhou/train_files.txt .*no pinned SHA-256 "
                                        rf"\(saw {sha(published / 'train_files.txt')}\).*--trust-on-first-use"):
        download_splits(folders(data), table=table(published), progress=False)
    assert not (data / "splits" / "eigen_zhou" / "train_files.txt").exists()


def test_trust_on_first_use_records_the_hash_and_verifies_it_thereafter(tmp_path, published):
    data = tmp_path / "data"
    result = download_splits(folders(data), trust_on_first_use=True, table=table(published), progress=False)
    assert sorted(result["recorded"]) == sorted(result["installed"]) and len(result["installed"]) == 3
    assert (data / "splits" / "eigen_zhou" / "train_files.txt").read_text() == (published / "train_files.txt").read_text()
    lock = read_lock(data / "splits" / "splits.sha256")
    assert lock["m/eigen/test_files.txt"] == sha(published / "test_files.txt")
    # already installed and recorded: skipped
    assert len(download_splits(folders(data), table=table(published), progress=False)["skipped"]) == 3
    # the remote changes: a forced download now fails the recorded hash and leaves the file alone
    (published / "test_files.txt").write_text("tampered 1 l\n")
    with pytest.raises(DataError, match=r"(?s)m/eigen/test_files.txt .*does not match the pinned"):
        download_splits(folders(data), force=True, table=table(published), progress=False)
    assert "tampered" not in (data / "splits" / "eigen" / "test_files.txt").read_text()


def test_pinned_checksums_install_without_trust(tmp_path, published):
    data = tmp_path / "data"
    pinned = {"train": sha(published / "train_files.txt"), "test": "0" * 64}
    with pytest.raises(DataError, match=r"refused 2 file\(s\) \(installed 1\)"):
        download_splits(folders(data), table=table(published, pinned), progress=False)
    assert (data / "splits" / "eigen_zhou" / "train_files.txt").is_file()
    assert not (data / "splits" / "eigen" / "test_files.txt").exists()


def test_groups_select_files(tmp_path, published):
    data = tmp_path / "data"
    result = download_splits(folders(data), ["eigen"], trust_on_first_use=True, table=table(published), progress=False)
    assert result["installed"] == ["m/eigen/test_files.txt"]
    with pytest.raises(DataError, match="unknown split group"):
        download_splits(folders(data), ["nope"], table=table(published), progress=False)


def test_cityscapes_lists_are_converted_to_our_format(tmp_path, published):
    data = tmp_path / "data"
    download_splits(folders(data), ["cityscapes"], trust_on_first_use=True, table=table(published), progress=False)
    assert (data / "splits" / "cityscapes" / "val_files.txt").read_text().splitlines() == [
        "test berlin 000000 000019", "test bonn 000123 000019"]
    with pytest.raises(DataError, match=r"x.txt:1: expected"):
        convert_cityscapes_list(b"val frankfurt 1 l\n", "x.txt")


def test_unreachable_url_is_named(tmp_path):
    missing = tmp_path / "nowhere.txt"
    bad = [SplitFile("x", missing.as_uri(), None, "splits", "x.txt", "x")]
    with pytest.raises(DataError, match=r"nowhere.txt: download failed"):
        download_splits(folders(tmp_path), trust_on_first_use=True, table=bad, progress=False)


def test_the_table_points_at_the_canonical_files():
    urls = {f.dest: f.url for f in SPLIT_DOWNLOADS if f.folder == "splits"}
    assert urls["eigen_zhou/train_files.txt"] == (
        f"https://raw.githubusercontent.com/nianticlabs/monodepth2/{dl.MONODEPTH2_COMMIT}/splits/eigen_zhou/train_files.txt")
    assert urls["cityscapes/test_files.txt"].startswith("https://raw.githubusercontent.com/HalleyJiang/DiPE/")
    labels = [f for f in SPLIT_DOWNLOADS if f.group == "motion_labels"]
    assert len(labels) == 697 and labels[0].dest == "eigen/001.png"
    assert all(f.sha256 is None or len(f.sha256) == 64 for f in SPLIT_DOWNLOADS)


def test_download_command_line(tmp_path, published, monkeypatch, capsys):
    from dipe.cli import main

    monkeypatch.setattr(dl, "SPLIT_DOWNLOADS", table(published))
    args = ["data", "splits", "--download", "--profile", "smoke", "--set", f"data.root={tmp_path}"]
    assert main(args) == 2
    assert "no pinned SHA-256" in capsys.readouterr().err
    assert main(args + ["--trust-on-first-use"]) == 0
    assert (tmp_path / "splits" / "splits.sha256").is_file()
    assert (tmp_path / "splits" / "eigen" / "test_files.txt").is_file()
