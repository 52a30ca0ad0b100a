"""The report page's gains section: each tuned study's best trial and convergence."""

from armtrack.report import html


def test_convergence_table_shows_the_best_trial_and_when_it_was_reached():
    t = {"meta": {"studies": {"friction_step": {"smc": {"best_trial": 7, "best_so_far": [None, 3.0, 2.0] + [1.5] * 57}}}}}
    out = html._convergence_table(t)
    assert 'id="convergence"' in out
    # best trial 7, first reached after 4 trials, 60 in all; ∞ before the first feasible trial
    cells = [f"<td><span class=\"n\">{k}</span></td>" for k in (7, 4, 60)]
    assert "".join(cells) in out and "MAC (smc)" in out
    assert "10: 1.5, 20: 1.5, 40: 1.5, 60: 1.5" in out


def test_a_file_without_convergence_says_so():
    assert "records no convergence" in html._convergence_table({"meta": {}})
