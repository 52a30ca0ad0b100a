"""armtrack._jit: numba gets a cache folder it can write, or keeps its own choice; and the settings the kernels compile with."""

import os
import stat
from pathlib import Path

import pytest

from armtrack import _jit


def _writable_only(*ok):
    ok = {Path(p) for p in ok}
    return lambda folder: Path(folder) in ok


def test_numba_cache_dir_set_by_the_user_always_wins(tmp_path):
    env = {"NUMBA_CACHE_DIR": str(tmp_path / "mine")}
    assert _jit.choose_cache_dir(env, tmp_path / "pkg", tmp_path / "user", _writable_only()) is None


def test_numba_keeps_its_choice_when_the_package_or_the_user_cache_is_writable(tmp_path):
    pkg, user = tmp_path / "pkg", tmp_path / "user"
    assert _jit.choose_cache_dir({}, pkg, user, _writable_only(pkg / "__pycache__")) is None
    assert _jit.choose_cache_dir({}, pkg, user, _writable_only(user)) is None


def _temp_cache(tmp_path, **kw):
    return _jit.choose_cache_dir({}, tmp_path / "pkg", tmp_path / "user", _writable_only(), tmp=tmp_path, **kw)


def _private(folder) -> bool:
    st = os.lstat(folder)
    return stat.S_ISDIR(st.st_mode) and st.st_uid == os.getuid() and not st.st_mode & 0o077


def test_read_only_package_without_a_writable_home_gets_a_private_temp_cache(tmp_path):
    folder = _temp_cache(tmp_path)
    assert folder == str(tmp_path / f"armtrack-numba-cache-{os.getuid()}")
    assert _private(folder)
    assert _temp_cache(tmp_path) == folder  # the next process finds it and uses it: one compile per boot


@pytest.mark.parametrize("mode", [0o777, 0o775, 0o757, 0o1777])
def test_a_temp_cache_others_can_write_is_not_used(tmp_path, mode):
    shared = tmp_path / f"armtrack-numba-cache-{os.getuid()}"
    shared.mkdir()
    shared.chmod(mode)
    folder = _temp_cache(tmp_path)
    assert folder != str(shared) and Path(folder).parent == tmp_path and _private(folder)
    assert _temp_cache(tmp_path) != folder  # a fresh one each time: nothing another user planted is read


def test_a_temp_cache_of_another_user_is_not_used(tmp_path):
    other = os.getuid() + 1  # the folder is this process's; to the chooser it must be uid+1's
    shared = tmp_path / f"armtrack-numba-cache-{other}"
    shared.mkdir(mode=0o700)
    folder = _temp_cache(tmp_path, uid=other)
    assert folder != str(shared) and Path(folder).parent == tmp_path and Path(folder).is_dir()


def test_a_link_in_place_of_the_temp_cache_is_not_followed(tmp_path):
    target = tmp_path / "elsewhere"
    target.mkdir(mode=0o700)
    (tmp_path / f"armtrack-numba-cache-{os.getuid()}").symlink_to(target)
    folder = _temp_cache(tmp_path)
    assert Path(folder).parent == tmp_path and not Path(folder).is_symlink() and _private(folder)


def test_a_file_in_place_of_the_temp_cache_gives_a_fresh_folder(tmp_path):
    (tmp_path / f"armtrack-numba-cache-{os.getuid()}").write_text("x")
    folder = _temp_cache(tmp_path)
    assert Path(folder).parent == tmp_path and _private(folder)


def test_can_write_is_false_for_a_path_below_a_file(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert _jit._can_write(tmp_path / "new") is True
    assert _jit._can_write(blocker / "sub") is False


def test_kernels_compile_without_the_loop_vectorizer_and_the_setting_is_restored(monkeypatch):
    from numba.core import config

    monkeypatch.delenv("NUMBA_LOOP_VECTORIZE", raising=False)
    monkeypatch.setattr(config, "LOOP_VECTORIZE", 1)
    with _jit.kernel_compile_settings():
        assert config.LOOP_VECTORIZE == 0
    assert config.LOOP_VECTORIZE == 1


def test_an_explicit_loop_vectorize_setting_is_left_alone(monkeypatch):
    from numba.core import config

    monkeypatch.setenv("NUMBA_LOOP_VECTORIZE", "1")
    monkeypatch.setattr(config, "LOOP_VECTORIZE", 1)
    with _jit.kernel_compile_settings():
        assert config.LOOP_VECTORIZE == 1
