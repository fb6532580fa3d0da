"""The generated kernels' folder: imported code, so never a folder another user can write."""

from __future__ import annotations

import os
import stat

import pytest

from geardyn import cli
from geardyn.numerics import compiled


def test_group_writable_kernel_folder_is_refused(tmp_path):
    d = tmp_path / "k"
    d.mkdir()
    os.chmod(d, 0o777)
    with pytest.raises(PermissionError, match="writable by its group or by others"):
        compiled._private_dir(d)


@pytest.mark.skipif(not hasattr(os, "geteuid") or os.geteuid() != 0, reason="chown needs root")
def test_foreign_owned_kernel_folder_is_refused(tmp_path):
    d = tmp_path / "k"
    d.mkdir(mode=0o700)
    os.chown(d, 12345, 12345)
    with pytest.raises(PermissionError, match="belongs to user id 12345"):
        compiled._private_dir(d)


def test_a_link_is_refused(tmp_path):
    target = tmp_path / "elsewhere"
    target.mkdir(mode=0o700)
    (tmp_path / "k").symlink_to(target)
    with pytest.raises(PermissionError, match="not a folder"):
        compiled._private_dir(tmp_path / "k")


def test_new_private_folder_is_mode_0700(tmp_path):
    d = compiled._private_dir(tmp_path / "new")
    st = os.lstat(d)
    assert stat.S_IMODE(st.st_mode) & 0o077 == 0
    assert st.st_uid == os.getuid()


def test_fallback_avoids_a_planted_folder(tmp_path, monkeypatch):
    """The cache folder cannot be made; the temporary fallback exists, open to everyone: the
    kernels go to a fresh private folder instead, with a warning."""
    blocker = tmp_path / "file"
    blocker.write_text("")
    monkeypatch.setenv("GEARDYN_KERNEL_DIR", str(blocker / "kernels"))  # under a file: fails
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    planted = tmp / f"geardyn-kernels-{os.getuid()}"
    planted.mkdir()
    os.chmod(planted, 0o777)
    monkeypatch.setattr(compiled.tempfile, "tempdir", str(tmp))
    with pytest.warns(UserWarning, match="writable by its group or by others"):
        d = compiled._writable_dir()
    assert d != planted
    assert stat.S_IMODE(os.lstat(d).st_mode) & 0o077 == 0


def test_a_listed_command_that_fails_to_import_is_an_error(monkeypatch):
    monkeypatch.setattr(cli, "COMMAND_MODULES", cli.COMMAND_MODULES + ("no_such_command",))
    with pytest.raises(ModuleNotFoundError, match="no_such_command"):
        cli.build_parser()
