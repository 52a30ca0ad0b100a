"""Progress lines: frames redrawn in place on a terminal, a line per stage on a pipe."""

import io

from armtrack.cli._shared import Progress


class Terminal(io.StringIO):
    def isatty(self):
        return True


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


def test_on_a_terminal_progress_redraws_one_line_with_stage_counts_and_eta():
    out = Terminal()
    bar = Progress("reproduce", delay_s=0.0, stream=out)
    bar(0.5, stage="load change", done=5, total=10)
    bar(1.0, stage="load change", done=10, total=10)
    text = out.getvalue()
    assert text.startswith("\rreproduce    [###############...............]  50.0% load change 5/10, ETA ")
    assert text.endswith("100.0% load change 10/10\x1b[K\n")


def test_stages_that_run_side_by_side_get_one_line_each_on_a_pipe():
    out = io.StringIO()
    bar = Progress("reproduce", delay_s=0.0, stream=out)
    for k in range(300):
        bar(k / 400, stage=("draws a", "draws b", "rectangle")[k % 3], done=k, total=400)
    bar(1.0, stage="report", done=400, total=400)
    assert len(out.getvalue().splitlines()) == 4 + 7  # three starts, 10 % ... 70 %, the end
