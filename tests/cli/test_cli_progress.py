"""Progress lines: frames redrawn in place on a terminal, a line per stage on a pipe."""

import io

from armtrack.cli._shared import Progress


class Terminal(io.StringIO):
    def isatty(self):
        return True


class Clock:
    """A fake ``time.perf_counter`` moved by hand."""

    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t


def test_on_a_pipe_progress_writes_a_line_per_stage_and_the_end_never_frames():
    out = io.StringIO()
    bar = Progress("reproduce", delay_s=0.0, stream=out)
    for k in range(200):
        bar(k / 400, stage="rectangle" if k < 100 else "friction step", done=k, total=400)
    bar(1.0, stage="report", done=400, total=400)
    lines = out.getvalue().splitlines()
    assert "\r" not in out.getvalue()
    assert [ln.split("%")[1].split()[0] for ln in lines] == ["rectangle", "rectangle", "rectangle", "friction",
                                                             "friction", "friction", "report"]
    assert [ln.split("%")[0].split()[-1] for ln in lines] == ["0", "10", "20", "25", "30", "40", "100"]
    assert lines[3].startswith("reproduce: 25% friction step 100/400, ETA ")
    assert lines[-1] == "reproduce: 100% report 400/400"


def test_on_a_terminal_progress_redraws_one_line_with_stage_counts_and_eta(monkeypatch):
    import time

    clock = Clock()
    monkeypatch.setattr(time, "perf_counter", clock)
    out = Terminal()
    bar = Progress("reproduce", delay_s=0.0, stream=out)
    bar(0.0, stage="load change", done=0, total=10)
    clock.t = 5.0
    bar(0.5, stage="load change", done=5, total=10)
    clock.t = 10.0
    bar(1.0, stage="load change", done=10, total=10)
    text = out.getvalue()
    assert text.startswith("\rreproduce    [..............................]   0.0% load change 0/10\x1b[K")
    assert "\rreproduce    [###############...............]  50.0% load change 5/10, ETA 0:05\x1b[K" in text
    assert text.endswith("100.0% load change 10/10\x1b[K\n")


def test_stages_that_run_side_by_side_get_one_line_each_on_a_pipe():
    out = io.StringIO()
    bar = Progress("reproduce", delay_s=0.0, stream=out)
    for k in range(300):
        bar(k / 400, stage=("draws a", "draws b", "rectangle")[k % 3], done=k, total=400)
    bar(1.0, stage="report", done=400, total=400)
    assert len(out.getvalue().splitlines()) == 4 + 7  # three starts, 10 % ... 70 %, the end


def test_the_eta_is_the_rate_of_the_work_done_not_of_the_time_before_it(monkeypatch):
    """The bar is made, 40 s pass before the first run ends (kernels compiled, a pool
    started), then 639 runs end at 10 per second: from a tenth of the work on, the ETA is
    the time really left (within 1.5x), not the 40 s spread over the runs done."""
    import time

    clock = Clock()
    monkeypatch.setattr(time, "perf_counter", clock)
    out = io.StringIO()
    bar = Progress("reproduce", delay_s=0.0, stream=out)
    clock.t = 40.0
    total, etas = 639, {}
    for done in range(total + 1):
        clock.t = 40.0 + done / 10.0
        bar(done / total, stage="draws", done=done, total=total)
    for line in out.getvalue().splitlines():  # reproduce: 10% draws 64/639, ETA 0:58
        done = int(line.split("/")[0].split()[-1])
        if done >= total // 10 and done < total:
            m, s = line.split(", ETA ")[1].split(":")
            etas[done] = 60 * int(m) + int(s)
    assert len(etas) == 9, out.getvalue()
    for done, eta in etas.items():
        left = (total - done) / 10.0
        assert left / 1.5 <= eta <= 1.5 * left, (done, eta, left)


def test_stages_that_start_together_with_nothing_done_print_one_line(monkeypatch):
    """reproduce's eleven studies report 0 of 639 at once when they start: one line, not
    eleven; each stage's first run then gets its own."""
    out = io.StringIO()
    bar = Progress("reproduce", delay_s=0.0, stream=out)
    names = [f"study {k}" for k in range(11)]
    for name in names:
        bar(0.0, stage=name, done=0, total=639)
    assert out.getvalue().splitlines() == ["reproduce: 0% study 0 0/639"]
    bar(1 / 639, stage="study 5", done=1, total=639)
    assert out.getvalue().splitlines()[-1].startswith("reproduce: 0% study 5 1/639")


def test_the_eta_forgets_a_slow_start_of_the_work(monkeypatch):
    """reproduce's first units are its rectangle's IK grids, seconds each, while the
    studies' runs that follow end at 10 per second: from a tenth of the work on, the ETA is
    the time really left (within 1.5x), not the slow start spread over the rest."""
    import time

    clock = Clock()
    monkeypatch.setattr(time, "perf_counter", clock)
    out = io.StringIO()
    bar = Progress("reproduce", delay_s=0.0, stream=out)
    total, slow, etas = 639, 12, {}
    ends = [0.7 * k for k in range(slow + 1)]  # 12 units of 0.7 s each (two workers, IK grids)
    ends += [ends[-1] + (k - slow) / 10.0 for k in range(slow + 1, total + 1)]
    for done, t in enumerate(ends):
        clock.t = t
        bar(done / total, stage="draws", done=done, total=total)
    for line in out.getvalue().splitlines():
        done = int(line.split("/")[0].split()[-1])
        if total // 10 <= done < total:
            m, s = line.split(", ETA ")[1].split(":")
            etas[done] = 60 * int(m) + int(s)
    assert len(etas) == 9, out.getvalue()
    for done, eta in etas.items():
        left = ends[-1] - ends[done]
        assert left / 1.5 <= eta <= 1.5 * left, (done, eta, left)
