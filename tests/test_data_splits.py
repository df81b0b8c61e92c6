"""``python -m dipe data splits --download``: pinned checksums (the repository's, checked against
git snapshots of the two repositories), the lock file and the Cityscapes conversion -- all
through file:// URLs (no network)."""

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
    """The fake remote's files, pinned to their true hashes unless ``pinned`` says otherwise."""
    pinned = {"train": sha(remote / "train_files.txt"), "test": sha(remote / "test_files.txt"),
              "cs": sha(remote / "cs_val.txt"), **(pinned or {})}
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


def test_pinned_files_install_and_a_second_run_skips_them(tmp_path, published):
    data = tmp_path / "data"
    result = download_splits(folders(data), table=table(published), progress=False)
    assert len(result["installed"]) == 3 and result["skipped"] == []
    assert (data / "splits" / "eigen_zhou" / "train_files.txt").read_text() == (published / "train_files.txt").read_text()
    lock = read_lock(data / "splits" / "splits.sha256")
    assert lock["m/eigen/test_files.txt"] == sha(published / "test_files.txt")
    assert len(download_splits(folders(data), table=table(published), progress=False)["skipped"]) == 3
    # the remote changes: a forced download fails the pinned hash and leaves the file alone
    original = sha(published / "test_files.txt")
    (published / "test_files.txt").write_text("tampered 1 l\n")
    with pytest.raises(DataError, match=r"(?s)m/eigen/test_files.txt .*does not match the pinned"):
        download_splits(folders(data), force=True, table=table(published, {"test": original}), progress=False)
    assert "tampered" not in (data / "splits" / "eigen" / "test_files.txt").read_text()


def test_a_mismatching_file_is_refused_the_others_installed(tmp_path, published):
    data = tmp_path / "data"
    with pytest.raises(DataError, match=r"refused 1 file\(s\) \(installed 2\)"):
        download_splits(folders(data), table=table(published, {"test": "0" * 64}), progress=False)
    assert (data / "splits" / "eigen_zhou" / "train_files.txt").is_file()
    assert not (data / "splits" / "eigen" / "test_files.txt").exists()


def test_groups_select_files(tmp_path, published):
    data = tmp_path / "data"
    result = download_splits(folders(data), ["eigen"], table=table(published), progress=False)
    assert result["installed"] == ["m/eigen/test_files.txt"]
    with pytest.raises(DataError, match="unknown split group"):
        download_splits(folders(data), ["nope"], table=table(published), progress=False)


def test_cityscapes_lists_are_converted_to_our_format(tmp_path, published):
    data = tmp_path / "data"
    download_splits(folders(data), ["cityscapes"], table=table(published), progress=False)
    assert (data / "splits" / "cityscapes" / "val_files.txt").read_text().splitlines() == [
        "test berlin 000000 000019", "test bonn 000123 000019"]
    with pytest.raises(DataError, match=r"x.txt:1: expected"):
        convert_cityscapes_list(b"val frankfurt 1 l\n", "x.txt")


def test_unreachable_url_is_named(tmp_path):
    missing = tmp_path / "nowhere.txt"
    bad = [SplitFile("x", missing.as_uri(), "0" * 64, "splits", "x.txt", "x")]
    with pytest.raises(DataError, match=r"nowhere.txt: download failed"):
        download_splits(folders(tmp_path), table=bad, progress=False)


def test_the_table_points_at_the_canonical_files():
    urls = {f.dest: f.url for f in SPLIT_DOWNLOADS if f.folder == "splits"}
    assert urls["eigen_zhou/train_files.txt"] == (
        f"https://raw.githubusercontent.com/nianticlabs/monodepth2/{dl.MONODEPTH2_COMMIT}/splits/eigen_zhou/train_files.txt")
    assert urls["cityscapes/test_files.txt"].startswith("https://raw.githubusercontent.com/HalleyJiang/DiPE/")
    labels = [f for f in SPLIT_DOWNLOADS if f.group == "motion_labels"]
    assert len(labels) == 697 and labels[0].dest == "eigen/001.png"
    assert all(len(f.sha256) == 64 for f in SPLIT_DOWNLOADS)
    assert {f.dest for f in SPLIT_DOWNLOADS if f.group == "eigen_full"} == {
        "eigen_full/train_files.txt", "eigen_full/val_files.txt"}


# A few pinned values, each recomputed by hand from git snapshots at the pinned commits
# (`git -C <mirror> show <commit>:splits/<path> | sha256sum`, 2026-12-16):
HAND_CHECKED = {
    "monodepth2/eigen_zhou/train_files.txt": "00173a231642151c4693274e701ddd4cae7916520a757c7a94eae8e1173f7b0c",
    "monodepth2/eigen_full/train_files.txt": "1b491141d87b7af9e6706609b7ce858c198c3a4ca61d180c7dc90815d5f2a986",
    "monodepth2/odom/test_files_09.txt": "8b999b6f974041663ba2f8aa6456ea338089a272119b7edd702f352278f43d26",
    "dipe/cityscapes/test_files.txt": "22fc29d3708107318feacbdb3c03218b9660da19f4223938db4fb6518f6b2e90",
    "dipe/kitti_eigen/labels/001.png": "4f4a1a5c00055a0fc119af0d68ecd78d14d5eacadab0427a8eecf9e2b5a7b8de",
}


def test_every_published_file_is_pinned_and_spot_checks_match():
    pinned = {f.name: f.sha256 for f in SPLIT_DOWNLOADS}
    assert len(pinned) == len(SPLIT_DOWNLOADS) == 11 + 3 + 697
    for name, value in HAND_CHECKED.items():
        assert pinned[name] == value, name


def test_download_command_line(tmp_path, published, monkeypatch, capsys):
    from dipe.cli import main

    args = ["data", "splits", "--download", "--profile", "smoke", "--set", f"data.root={tmp_path}"]
    monkeypatch.setattr(dl, "SPLIT_DOWNLOADS", table(published, {"test": "0" * 64}))
    assert main(args) == 2
    assert "does not match the pinned" in capsys.readouterr().err
    monkeypatch.setattr(dl, "SPLIT_DOWNLOADS", table(published))
    assert main(args) == 0
    assert (tmp_path / "splits" / "splits.sha256").is_file()
    assert (tmp_path / "splits" / "eigen" / "test_files.txt").is_file()
