"""The "compiling …" notice: one line per process, however many loops compile."""

from armtrack.sim import _kernels as K


def test_compile_notice_is_printed_once_per_process(monkeypatch, capsys):
    monkeypatch.setattr(K._CompileNotice, "shown", False)
    for _ in range(3):  # e.g. three controllers' loops compiled in one reproduce
        notice = K._CompileNotice()
        notice.on_start(None)
        notice.on_end(None)
    err = capsys.readouterr().err
    assert err.count(K.COMPILING_MESSAGE) == 1
    assert err.strip() == K.COMPILING_MESSAGE
