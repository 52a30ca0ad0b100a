"""armtrack._jit: numba gets a cache folder it can write, or keeps its own choice; and the settings the kernels compile with."""

from pathlib import Path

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


def test_read_only_package_without_a_writable_home_gets_a_temp_cache(tmp_path):
    folder = _jit.choose_cache_dir({}, tmp_path / "pkg", tmp_path / "user", _writable_only())
    assert folder is not None and Path(folder).name.startswith("armtrack-numba-cache-")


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
