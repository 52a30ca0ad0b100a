"""The paper's claims as data, each decided by a rule under every accepted alternative.

:data:`CLAIMS` is the one table: for each claim its id, the paper's words (verbatim,
abridged only with …) and section, our reading where the words need one, its kind
(:data:`PAPER` or :data:`EXTENSION`, ours, listed apart and never counted), the metrics it
reads, its rule, the alternatives a careful reader would accept for our choices
(:data:`AXES`), and ``cannot_fail``, the reason a rule cannot fail by construction (such a
claim is said to be so, not counted as confirmed). Every rule's text is generated from
the constants that compute it.

:mod:`armtrack.experiments.verdicts` decides them (:func:`~armtrack.experiments.verdicts.judge`),
by the share rule whose constants are here (:data:`CONFIDENCE_LEVEL`, :data:`SHARE_CONFIRMED`,
:data:`SHARE_REJECTED`, :data:`MIN_DRAWS`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

from armtrack.experiments import published


__all__ = [
    "MAGNITUDE_FACTOR", "ORDER_TOLERANCE_REL", "ACC_JUMP_TOL", "BAND_STATS", "CONVERGENCE_THRESHOLDS_RAD",
    "RECOVERY_THRESHOLDS_RAD", "RECOVERY_WINDOW_S", "IK_BRANCHES", "BOUND_READINGS", "SENSITIVITY_STATS",
    "APPROX_WINDOWS", "CONFIDENCE_LEVEL", "SHARE_CONFIRMED", "SHARE_REJECTED", "MIN_DRAWS", "PAPER", "EXTENSION",
    "CONFIRMED", "NOT_CONFIRMED", "INCONCLUSIVE", "CANNOT_FAIL", "NOT_JUDGED", "VERDICTS", "HOLDS", "FAILS",
    "UNDECIDED", "Claim", "CLAIMS", "AXES", "magnitude_rule_text", "recovery_window_s", "fmt", "tag", "lt",
    "within_bound", "at_magnitude",
]

# ----------------------------------------------------------------------------- constants
#: A number the paper reports is matched when ours is within this factor of it, either
#: way; a bound it states ("within", "not more than") is met when ours is at most this
#: factor times the bound; "barely changes" means every setting within this factor of
#: the smallest.
MAGNITUDE_FACTOR = 2.0
#: "a < b" holds only when a is below b by more than this share of b (equal numbers,
#: e.g. a change every planner shares, do not order).
ORDER_TOLERANCE_REL = 1e-6
#: An acceleration jump above this [rad/s²] at a via point makes a planner's jerk an impulse.
ACC_JUMP_TOL = 1e-3
#: The band as the paper's "fluctuates within ±x": the strict max of |e| over the window,
#: or its 95th percentile ("mainly fluctuates").
BAND_STATS = {"max": "band", "p95": "band_p95"}
#: Thresholds of "converged" for Γ_w's convergence time [rad] (1e-3 is the shipped one).
CONVERGENCE_THRESHOLDS_RAD = (5e-4, 1e-3, 2e-3)
#: Thresholds of "recovered" after the friction step, joint 1 [rad] (the paper's AFNNC band
#: 2e-6, and 5e-6, 1e-5).
RECOVERY_THRESHOLDS_RAD = (2e-6, 5e-6, 1e-5)
#: Recovery after the friction step is timed over [step, step + this) [s]: it ends before
#: the reference's next joint velocity reversal (joint 2 at 13.46 s, joint 1 at 13.81 s),
#: whose error spike is no part of the recovery (:func:`recovery_window_s`; reproduce
#: records the reversal times, a test reads them off the shipped reference).
RECOVERY_WINDOW_S = 3.0
#: How a bound the paper states ("within ±x", "not more than x") is read: ours at most
#: this factor times it (the magnitude rule's slack, the default) or strictly.
BOUND_READINGS = {"2× the bound": MAGNITUDE_FACTOR, "strict": 1.0}
#: What "not different" compares across Table 2's settings: the paper's window means
#: (Fig. 6-7), or the whole run's band from SENSITIVITY_BAND_FROM_S (max or 95th percentile).
SENSITIVITY_STATS = {"window means": None, "band": "band", "band p95": "band_p95"}
#: The window of max |F − F̂| (AFNNC's and RBF's approximation error): the whole run from
#: 1 s, or the load change's steady-state window (no jump inside).
APPROX_WINDOWS = {"from 1 s": "approx_error_max", "steady state": "approx_error_steady"}
#: The two valid IK branches of the rectangle, with how each is seeded.
IK_BRANCHES = {
    "elbow-up": "seeded from the home q = 0 (the paper's p0 = 0; our default)",
    "elbow-down": "seeded from the elbow-up first solution with the elbow flipped (q2 + q3, −q3)",
}
#: Each share over draws carries its exact binomial (Clopper–Pearson) interval at this level.
CONFIDENCE_LEVEL = 0.95
#: Counted verdict: confirmed when the share's interval starts at or above this under every
#: alternative ...
SHARE_CONFIRMED = 0.90
#: ... not confirmed when it ends at or below this under every alternative.
SHARE_REJECTED = 0.10
#: The fewest draws with which a claim can be confirmed: n of n draws give an interval
#: starting at 0.025^(1/n), at least SHARE_CONFIRMED from 36 draws on.
MIN_DRAWS = 36

#: Windows the rules read [s] (the studies of :mod:`armtrack.experiments.reproduce` measure
#: over the same constants): the friction step, the band after it, Table 2's band start,
#: Fig. 6-7's mean windows (joint 1, joint 2) and Fig. 8(b)'s max window.
FRICTION_STEP_S = 10.0
FRICTION_BAND_FROM_S = 10.5
SENSITIVITY_BAND_FROM_S = 2.0
MEAN_WINDOW_J1_S = (3.0, 3.3)
MEAN_WINDOW_J2_S = (5.0, 5.3)
GAMMA_C_WINDOW_S = (1.0, 2.0)

PAPER, EXTENSION = "paper claim", "our extension"
#: The experiments judged over seeded draws of the plant (the comparisons at tuned gains,
#: the sensitivity at Table 2's settings); the rectangle, deterministic, over its alternatives.
DRAWN = ("sensitivity", "friction_step", "load_change")
CONFIRMED, NOT_CONFIRMED, INCONCLUSIVE = "confirmed", "not confirmed", "inconclusive"
CANNOT_FAIL, NOT_JUDGED = "cannot fail", "not judged"
VERDICTS = (CONFIRMED, NOT_CONFIRMED, INCONCLUSIVE, CANNOT_FAIL, NOT_JUDGED)
#: How one alternative reads: the claim holds, fails, or the draws leave it undecided.
HOLDS, FAILS, UNDECIDED = "holds", "fails", "undecided"

PLANNERS = published.PLANNERS
FOUR = published.PAPER_CONTROLLERS


def _g(x: float) -> str:
    return f"{x:g}"


_SUP = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")


def fmt(x, digits: int = 3) -> str:
    """A number for people (the page's one formatter): ``digits`` significant digits,
    ``2.07×10⁻⁷`` for small or large magnitudes, "0" for a rounding residue, "yes"/"no",
    "∞", "—" for none; a list as ``(a, b)``."""
    if x is None:
        return "—"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, str):
        return x
    if isinstance(x, int):
        return str(x)
    if isinstance(x, (list, tuple)):
        return "(" + ", ".join(fmt(v, digits) for v in x) + ")"
    x = float(x)
    if math.isnan(x):
        return "—"
    if math.isinf(x):
        return "∞" if x > 0 else "−∞"
    if abs(x) < 1e-15:
        return "0"
    e = math.floor(math.log10(abs(x)))
    if -3 <= e < 4:
        r = f"{x:.{digits}g}"
        return (str(int(round(x))) if "e" in r else r).replace("-", "−")
    m = x / 10 ** e
    ms = f"{m:.{digits - 1}f}".rstrip("0").rstrip(".")
    if ms in ("10", "−10", "-10"):
        ms, e = "1", e + 1
    return f"{ms.replace('-', '−')}×10{str(e).translate(_SUP)}"


def tag(x: float) -> str:
    """A threshold as a metric-name suffix without a dot: 5e-4 -> "5e-4"."""
    return f"{x:.0e}".replace("e-0", "e-").replace("e+0", "e")


def _w(window) -> str:
    return f"[{window[0]:g}, {window[1]:g}) s"


def magnitude_rule_text() -> str:
    """The one magnitude rule, in words, from :data:`MAGNITUDE_FACTOR`."""
    f = _g(MAGNITUDE_FACTOR)
    return (f"A number the paper reports is matched when ours is within a factor {f} of it, either way; a bound "
            f"it states (“within”, “not more than”) is met when ours is at most {f}× the bound; settings “barely "
            f"differ” when each is within {f}× of the smallest. “a < b” holds when a is below b by more than "
            f"{tag(ORDER_TOLERANCE_REL)} of b.")


def at_magnitude(ours, paper) -> bool | None:
    if ours is None or paper is None:
        return None
    return paper / MAGNITUDE_FACTOR <= ours <= paper * MAGNITUDE_FACTOR


def within_bound(ours, bound, factor: float = MAGNITUDE_FACTOR) -> bool | None:
    if ours is None:
        return None
    return ours <= factor * bound


def recovery_window_s(duration_s: float) -> float:
    """Length of the recovery window after the friction step [s]: :data:`RECOVERY_WINDOW_S`,
    or up to the run's end in a shorter run (``--quick``)."""
    return min(RECOVERY_WINDOW_S, duration_s - FRICTION_STEP_S)



def lt(a, b) -> bool | None:
    """a < b beyond :data:`ORDER_TOLERANCE_REL`; None (never settled) counts as +inf."""
    a = math.inf if a is None else a
    b = math.inf if b is None else b
    if math.isinf(a) and math.isinf(b):
        return False
    return a < b - ORDER_TOLERANCE_REL * abs(b) if math.isfinite(b) else True


def _all(*xs) -> bool | None:
    if any(x is None for x in xs):
        return None
    return all(xs)


# ----------------------------------------------------------------------------- axes
#: Alternative axes: name -> (what it varies, values in display order, default).
AXES = {
    "ik_branch": ("IK branch of the rectangle", tuple(IK_BRANCHES), "elbow-up"),
    "spacing_cm": ("waypoint spacing [cm] (the paper gives none)", None, 5.0),  # values: the run's spacings
    "band_stat": ("band statistic", tuple(BAND_STATS), "max"),
    "threshold_rad": ("convergence threshold [rad]", CONVERGENCE_THRESHOLDS_RAD, 1e-3),
    "recovery_rad": ("recovery threshold after the friction step [rad]", RECOVERY_THRESHOLDS_RAD, 5e-6),
    "bound_reading": ("reading of a bound the paper states", tuple(BOUND_READINGS), "2× the bound"),
    "sens_stat": ("what “not different” compares across settings", tuple(SENSITIVITY_STATS), "window means"),
    "approx_window": ("window of max |F − F̂|", tuple(APPROX_WINDOWS), "from 1 s"),
}


# ----------------------------------------------------------------------------- the table
@dataclass(frozen=True, kw_only=True)
class Claim:
    """One claim of the paper (or one of ours), as data; every field by keyword.

    Attributes
    ----------
    id, section : str
    words : the paper's words, verbatim (abridged only with …)
    reading : how we read the words where they need it ("" when they state the rule)
    kind : :data:`PAPER` or :data:`EXTENSION`
    experiment : ``rectangle`` | ``sensitivity`` | ``friction_step`` | ``load_change``
    metrics : the metrics the rule reads (our generic names)
    rule : ``verdicts.View -> bool | None`` (None: a number it needs is missing)
    rule_text : ``() -> str``, generated from the constants ``rule`` uses
    alternatives : axes of :data:`AXES` the claim is re-decided over
    numbers : ``verdicts.View -> {label: value}``, what the page shows beside the paper's
    paper : ``{label: the paper's number}`` for the same labels
    cannot_fail : why the rule cannot fail by construction ("" if it can)
    """

    id: str
    section: str
    words: str
    reading: str = ""
    kind: str = PAPER
    experiment: str
    metrics: tuple
    rule: Callable = field(repr=False)
    rule_text: Callable = field(repr=False)
    alternatives: tuple = ()
    numbers: Callable = field(default=lambda v: {}, repr=False)
    paper: dict = field(default_factory=dict)
    cannot_fail: str = ""


def _pm(v, m, key):
    x = v.values.get(m)
    return None if x is None else getattr(x, key)


def _mean_max(v, m, key):
    x = _pm(v, m, key)
    return None if x is None else max(abs(a) for a in x)


def _jerk_max(v, m):
    x = v.values.get(m)
    if x is None:
        return None
    return math.inf if (x.max_acceleration_jump_rad_s2 or 0.0) > ACC_JUMP_TOL else x.max_jerk_max


def _smallest(vals: dict, who) -> bool | None:
    if any(x is None for x in vals.values()):
        return None
    return all(lt(vals[who], x) for k, x in vals.items() if k != who)


def _largest(vals: dict, who) -> bool | None:
    if any(x is None for x in vals.values()):
        return None
    return all(lt(x, vals[who]) for k, x in vals.items() if k != who)


_RECT_ALTS = ("ik_branch", "spacing_cm")
_PR = published.rectangle()
_T1 = published.table1()["summary"]
_SP = published.sensitivity()
_FB = published.friction_bands()
_T3 = published.table3()
_FR = published.fnn_response()
def _bound_text() -> str:
    return f"a bound is met at most {_g(MAGNITUDE_FACTOR)}× the bound (alternative: strictly)"


def _band_claims() -> list[Claim]:
    def smallest(v):
        return _all(*(_smallest({c: v.m(c, f"band.j{j}") for c in FOUR}, "afnnc") for j in (1, 2)))

    def band_mag(v):
        return v.bound(v.m("afnnc", "band"), max(_FB["afnnc"]))

    others = [c for c in FOUR if c != "afnnc"]
    want2 = sorted(others, key=lambda c: _FB[c][1])

    def order(v):
        j1 = {c: v.m(c, "band.j1") for c in others}
        j2 = {c: v.m(c, "band.j2") for c in others}
        if None in j1.values() or None in j2.values():
            return None
        ok2 = all(lt(j2[a], j2[b]) for a, b in zip(want2, want2[1:]))
        ok1 = lt(j1["rbf"], j1["ntsm"]) and lt(j1["rbf"], j1["smc"])
        return ok1 and ok2

    def faster(v):
        if v.values.get("afnnc") is None or v.values.get("rbf") is None:
            return None
        return lt(v.m("afnnc", "recovery_s.j1"), v.m("rbf", "recovery_s.j1"))

    bands = lambda v: {f"{published.paper_name(c)} band, joint {j} [rad]": v.m(c, f"band.j{j}")  # noqa: E731
                       for j in (1, 2) for c in FOUR}
    paper_b = {f"{published.paper_name(c)} band, joint {j} [rad]": _FB[c][j - 1] for j in (1, 2) for c in FOUR}
    bands3 = lambda v: {k: x for k, x in bands(v).items() if not k.startswith("AFNNC")}  # noqa: E731
    paper_b3 = {k: x for k, x in paper_b.items() if not k.startswith("AFNNC")}
    w2 = " < ".join(published.paper_name(c) for c in want2)
    return [
        Claim(id="fric_afnnc_smallest", section="3.3 / Fig. 9",
              words="From Fig. 9(a), for joint 1, when the friction coefficient changes abruptly, … Its track tracking "
                    "error mainly fluctuates in the range of ±0.2×10⁻⁵ rad. The error fluctuation range of RBF is "
                    "±0.2×10⁻⁴ rad. NTS and MAC have a wider error range. For joint 2, the track tracking error of "
                    "AFNNC fluctuates within ±0.2×10⁻⁵ rad … It shows that the performance of AFNNC controller "
                    "studied is better.",
              reading="“Better” as the smallest band on each joint.",
              experiment="friction_step", metrics=("band.j1", "band.j2"), rule=smallest,
              rule_text=lambda: f"On each joint AFNNC's band after the step (over [{FRICTION_BAND_FROM_S:g} s, end)) "
                                "is below RBF's, NTS's and MAC's.",
              alternatives=("band_stat",), numbers=bands, paper=paper_b),
        Claim(id="fric_afnnc_band", section="3.3 / Fig. 9; Sec. 4, conclusion 4",
              words="Its track tracking error mainly fluctuates in the range of ±0.2×10⁻⁵ rad.",
              experiment="friction_step", metrics=("band",), rule=band_mag,
              rule_text=lambda: f"AFNNC's band after the step (max over joints) is within the paper's "
                                f"{tag(max(_FB['afnnc']))} rad; {_bound_text()}.",
              alternatives=("band_stat", "bound_reading"),
              numbers=lambda v: {"AFNNC band, max over joints [rad]": v.m("afnnc", "band")},
              paper={"AFNNC band, max over joints [rad]": max(_FB["afnnc"])}),
        Claim(id="fric_order", section="3.3 / Fig. 9",
              words="From Fig. 9(a), for joint 1, … The error fluctuation range of RBF is ±0.2×10⁻⁴ rad. NTS and MAC "
                    "have a wider error range. For joint 2, … the error of RBF fluctuates within ±0.3×10⁻⁴ rad. The "
                    "error ranges for NTS and MAC are ±0.4×10⁻⁴ rad and ±0.35×10⁻⁴ rad.",
              reading="The order of the three baselines' bands; AFNNC's place is fric_afnnc_smallest's, not "
                      "counted again.",
              experiment="friction_step", metrics=("band.j1", "band.j2"), rule=order,
              rule_text=lambda: f"Our bands order joint 2 as {w2} and joint 1 as RBF < each of NTS and MAC.",
              alternatives=("band_stat",), numbers=bands3, paper=paper_b3),
        Claim(id="fric_afnnc_faster_than_rbf", section="3.3 / Fig. 9(a)",
              words="From Fig. 9(a), for joint 1, when the friction coefficient changes abruptly, the convergence "
                    "speed of AFNNC is faster than that of RBF controller.",
              reading="Convergence after the step as the time from the step until |e1| stays below a threshold, "
                      "within a window that ends before the reference's next joint-1 velocity reversal.",
              experiment="friction_step", metrics=("recovery_s.j1",), rule=faster,
              rule_text=lambda: f"AFNNC's recovery on joint 1 (the time from the step at {FRICTION_STEP_S:g} s until "
                                f"|e1| stays below the recovery threshold for the rest of [step, step + "
                                f"{RECOVERY_WINDOW_S:g} s); not recovered in the window = ∞) is shorter than RBF's.",
              alternatives=("recovery_rad",),
              numbers=lambda v: {f"{published.paper_name(c)} recovery, joint 1 [s after the step]":
                                 v.m(c, "recovery_s.j1") for c in ("afnnc", "rbf")}),
    ]


_COLS = (("jump_5s", 0, "jump error at the first load jump"), ("jump_17s", 1, "jump error at the second load jump"),
         ("steady_state", 2, "steady-state error"))


def _load_claims() -> list[Claim]:
    def lowest(v):
        return _all(*(_smallest({c: v.m(c, k) for c in FOUR}, "afnnc") for k, _, _ in _COLS))

    def values(v):
        return _all(*(at_magnitude(v.m("afnnc", k), _T3["afnnc"][i]) for k, i, _ in _COLS))

    def fnn(v):
        return _all(*(v.bound(v.m("afnnc", k), _FR["response_time_s"])
                      for k in ("approx_response_5s", "approx_response_17s")))

    def fnn_rbf(v):
        if v.values.get("afnnc") is None or v.values.get("rbf") is None:
            return None
        return all(lt(v.m("afnnc", k), v.m("rbf", k)) for k in ("approx_response_5s", "approx_response_17s"))

    def fits(v):
        a, r = v.m("afnnc", "approx_error"), v.m("rbf", "approx_error")
        return None if None in (a, r) else lt(a, r)

    def err_range(v):
        return v.bound(v.m("afnnc", "approx_error"), _FR["error_band_nm"])

    t3 = lambda v: {f"{published.paper_name(c)} {lab} [rad]": v.m(c, k) for k, _, lab in _COLS for c in FOUR}  # noqa: E731
    t3p = {f"{published.paper_name(c)} {lab} [rad]": _T3[c][i] for k, i, lab in _COLS for c in FOUR}
    resp = lambda v: {f"{published.paper_name(c)} response after jump {i} [s]": v.m(c, k)  # noqa: E731
                      for c in ("afnnc", "rbf") for i, k in ((1, "approx_response_5s"), (2, "approx_response_17s"))}
    approx = lambda v: {f"{published.paper_name(c)} max |F − F̂| [N·m]": v.m(c, "approx_error")  # noqa: E731
                        for c in ("afnnc", "rbf")}
    out = [
        Claim(id="load_table3", section="3.3 / Table 3",
              words="From Table 3, the jump error of AFNNC is 2×10⁻⁴ rad when t = 5 s, and 0.6×10⁻³ rad when t = 17 s, "
                    "which is lower than RBF. Its steady-state error is 0.5×10⁻⁴ rad, and the error is 1×10⁻⁴ rad "
                    "lower, indicating that AFNNC has better tracking accuracy. The jump error and steady-state error "
                    "of NTS and MAC are much larger than that of AFNNC.",
              reading="“Lower” in every Table 3 column against each of RBF, NTS and MAC (the 1×10⁻⁴ rad gap is not "
                      "judged).",
              experiment="load_change", metrics=tuple(k for k, _, _ in _COLS), rule=lowest,
              rule_text=lambda: "In each Table 3 column (both jump errors and the steady-state error, max over joints) "
                                "AFNNC is below RBF, NTS and MAC.", numbers=t3, paper=t3p),
        Claim(id="load_afnnc_values", section="3.3 / Table 3",
              words="From Table 3, the jump error of AFNNC is 2×10⁻⁴ rad when t = 5 s, and 0.6×10⁻³ rad when t = 17 s, "
                    "… Its steady-state error is 0.5×10⁻⁴ rad …",
              experiment="load_change", metrics=tuple(k for k, _, _ in _COLS), rule=values,
              rule_text=lambda: f"Each of AFNNC's three Table 3 numbers is within a factor {_g(MAGNITUDE_FACTOR)} of "
                                "the paper's.",
              numbers=lambda v: {f"AFNNC {lab} [rad]": v.m("afnnc", k) for k, _, lab in _COLS},
              paper={f"AFNNC {lab} [rad]": _T3["afnnc"][i] for k, i, lab in _COLS}),
        Claim(id="fnn_response", section="3.3 / Fig. 10(b); Sec. 4, conclusion 4",
              words="The response time is within 0.03 s …",
              experiment="load_change", metrics=("approx_response_5s", "approx_response_17s"), rule=fnn,
              rule_text=lambda: f"After each load jump AFNNC's response time (until |F − F̂| is back within "
                                f"±{_FR['error_band_nm']:g} N·m for 0.1 s, max over joints) is within the paper's "
                                f"{_FR['response_time_s']:g} s; {_bound_text()}.",
              alternatives=("bound_reading",), numbers=resp,
              paper={"AFNNC response after jump 1 [s]": _FR["response_time_s"],
                     "AFNNC response after jump 2 [s]": _FR["response_time_s"]}),
        Claim(id="fnn_faster_than_rbf", section="3.3 / Fig. 10(b)",
              words="When the load suddenly changes from 2 kg to 3 kg, RBF and FNN are used in the experiment to "
                    "compare the approximation error of the nonlinear function. … In Fig. 10(b), the approximation "
                    "error curve of FNN converges faster and has less response time in case of sudden change.",
              reading="Faster than RBF, the other approximating controller of the comparison.",
              experiment="load_change", metrics=("approx_response_5s", "approx_response_17s"), rule=fnn_rbf,
              rule_text=lambda: "After each load jump AFNNC's response time is shorter than RBF's.", numbers=resp),
        Claim(id="fnn_fits_better", section="3.3 / Fig. 10(a)",
              words="The approximate function curve of FNN has the same trend as the original function, and the "
                    "fitting effect is better.",
              reading="“Fits better” than the other approximating controller, RBF: a smaller max |F − F̂|.",
              experiment="load_change", metrics=("approx_error",), rule=fits,
              rule_text=lambda: "AFNNC's max |F − F̂| (max over joints) is below RBF's.",
              alternatives=("approx_window",), numbers=approx),
        Claim(id="fnn_error_range", section="3.3 / Fig. 10(b); Sec. 4, conclusion 4",
              words="… and the error range is ± 2 Nm.",
              experiment="load_change", metrics=("approx_error",), rule=err_range,
              rule_text=lambda: f"AFNNC's max |F − F̂| (max over joints) is within the paper's "
                                f"±{_FR['error_band_nm']:g} N·m; {_bound_text()}.",
              alternatives=("approx_window", "bound_reading"),
              numbers=lambda v: {"AFNNC max |F − F̂| [N·m]": v.m("afnnc", "approx_error")},
              paper={"AFNNC max |F − F̂| [N·m]": _FR["error_band_nm"]}),
    ]
    for k, i, lab in _COLS:
        want = sorted(FOUR, key=lambda c: _T3[c][i])

        def full(v, k=k, want=want):
            vals = [v.m(c, k) for c in want]
            if None in vals:
                return None
            return all(lt(a, b) for a, b in zip(vals, vals[1:]))

        out.append(Claim(
            id=f"ext_table3_order_{k}", section="3.3 / Table 3",
            words=f"Table 3's full order by {lab}: " + " < ".join(published.paper_name(c) for c in want)
            + " (the table's numbers; the text claims less).",
            kind=EXTENSION, experiment="load_change", metrics=(k,), rule=full,
            rule_text=lambda lab=lab, want=want: f"Sorting our {lab} gives "
            + " < ".join(published.paper_name(c) for c in want) + ".",
            numbers=lambda v, k=k, lab=lab: {f"{published.paper_name(c)} {lab} [rad]": v.m(c, k) for c in FOUR},
            paper={f"{published.paper_name(c)} {lab} [rad]": _T3[c][i] for c in FOUR}))
    return out


def _sens_claims() -> list[Claim]:
    def rows(v, row):
        return v.values.get(row) or []

    def barely(v, row):
        cells = rows(v, row)
        if len(cells) != 3:
            return None
        stat = SENSITIVITY_STATS[v.alt.get("sens_stat", "window means")]
        out = []
        for m in (("e1_mean_3s", "e2_mean_5s") if stat is None else (stat,)):
            vals = [c.get(m) for c in cells]
            if None in vals or min(vals) <= 0:
                return None
            out.append(max(vals) <= MAGNITUDE_FACTOR * min(vals))
        return all(out)

    def gamma_w(v):
        cells = rows(v, "gamma_w")
        if len(cells) != 3:
            return None
        conv = [c.get(v.name("convergence_time_s")) for c in cells]
        band = [c.get(v.name("band")) for c in cells]
        if None in (band[0], band[2]):
            return None
        return lt(conv[2], conv[0]) and lt(band[2], band[0])

    def gamma_w_values(v):
        cells = rows(v, "gamma_w")
        if len(cells) != 3:
            return None
        c1, c3 = cells[0].get(v.name("convergence_time_s")), cells[2].get(v.name("convergence_time_s"))
        b1, b3 = cells[0].get(v.name("band")), cells[2].get(v.name("band"))
        return _all(at_magnitude(c1, _SP["gamma_w_small"]["convergence_time_s"]),
                    at_magnitude(c3, _SP["gamma_w_large"]["convergence_time_s"]),
                    v.bound(b1, _SP["gamma_w_small"]["band_rad"]),
                    at_magnitude(b3, _SP["gamma_w_large"]["band_rad"]))

    def too_large(v):
        cells = rows(v, "gamma_w")
        if len(cells) != 3:
            return None
        b2, b3 = cells[1].get(v.name("band")), cells[2].get(v.name("band"))
        return None if None in (b2, b3) else lt(b2, b3)

    def gamma_c(v):
        cells = rows(v, "gamma_c")
        m = [c.get("max_e_1_2s") for c in cells]
        if len(m) != 3 or None in m:
            return None
        return lt(m[0], m[2]) and lt(m[1], m[2])

    def gamma_c_value(v):
        cells = rows(v, "gamma_c")
        return at_magnitude(cells[2].get("max_e_1_2s"), _SP["gamma_c_small"]["max_error_rad"]) \
            if len(cells) == 3 else None

    def sens_numbers(row, metrics):
        def f(v):
            cells = rows(v, row)
            return {f"{lab}, setting {k + 1}": c.get(v.name(m)) for m, lab in metrics for k, c in enumerate(cells)}
        return f

    w_lab = (("e1_mean_3s", "mean |e1| over 3–3.3 s [rad]"), ("e2_mean_5s", "mean |e2| over 5–5.3 s [rad]"),
             ("band", "band from 2 s [rad]"), ("band_p95", "band p95 from 2 s [rad]"))
    wp = {f"{lab}, setting {k + 1}": x for (m, lab), key in zip(w_lab, ("w_init_mean_error_joint1_3_3p3s",
                                                                       "w_init_mean_error_joint2_5_5p3s"))
          for k, x in enumerate(_SP[key]["values"])}
    cp = {f"{lab}, setting {k + 1}": x for (m, lab), key in zip(w_lab, ("c_init_mean_error_fig7b_3_3p3s",
                                                                       "c_init_mean_error_fig7a_5_5p3s"))
          for k, x in enumerate(_SP[key]["values"])}
    gw_lab = (("convergence_time_s", "convergence time [s]"), ("band", "band [rad]"))
    gw_paper = {"convergence time [s], setting 1": _SP["gamma_w_small"]["convergence_time_s"],
                "convergence time [s], setting 3": _SP["gamma_w_large"]["convergence_time_s"],
                "band [rad], setting 1": _SP["gamma_w_small"]["band_rad"],
                "band [rad], setting 3": _SP["gamma_w_large"]["band_rad"]}
    not_diff = (f"the largest over the smallest of the three settings is within {_g(MAGNITUDE_FACTOR)}× for mean |e1| "
                f"over {_w(MEAN_WINDOW_J1_S)} and mean |e2| over {_w(MEAN_WINDOW_J2_S)} (alternatives: for the band, "
                f"max or 95th percentile of |e|, max over joints, over [{SENSITIVITY_BAND_FROM_S:g} s, end))")
    t2 = published.table2()
    return [
        Claim(id="sens_w_init", section="3.2 / Fig. 6",
              words="From Fig. 6, the tracking error results obtained by selecting different FNN weight coefficient "
                    "matrices are not different. … It shows that the weight coefficient matrix Ŵ(0) does not affect "
                    "the controller performance obviously.",
              experiment="sensitivity", metrics=("e1_mean_3s", "e2_mean_5s", "band", "band_p95"),
              rule=lambda v: barely(v, "w_init"),
              rule_text=lambda: f"Across the three Ŵ(0) settings (D, E, F) {not_diff}.",
              alternatives=("sens_stat",), numbers=sens_numbers("w_init", w_lab), paper=wp),
        Claim(id="sens_c_init", section="3.2 / Fig. 7",
              words="From Fig. 7(a), the tracking error results of different initial values of Gausky function are "
                    "not significantly different, and the overall trend is basically the same.",
              experiment="sensitivity", metrics=("e1_mean_3s", "e2_mean_5s", "band", "band_p95"),
              rule=lambda v: barely(v, "c_init"),
              rule_text=lambda: f"Across the three c(0)-with-κ(0) settings {not_diff}.",
              alternatives=("sens_stat",), numbers=sens_numbers("c_init", w_lab), paper=cp),
        Claim(id="sens_gamma_w", section="3.2 / Fig. 8(a)",
              words="When the value of Γ_w is small, the error convergence speed is slow, about 0.14 s before "
                    "convergence. And the fluctuation range of steady-state error is large … When Γ_w is large, its "
                    "convergence speed is faster. It completes convergence in about 0.07 s, and has small "
                    "steady-state error.",
              experiment="sensitivity", metrics=("convergence_time_s", "band"), rule=gamma_w,
              rule_text=lambda: f"With Γ_w = {t2['gamma_w'][2]:g} (setting 3) the convergence time (until |e| stays "
                                f"below the threshold, max over joints) is shorter and the band over "
                                f"[{SENSITIVITY_BAND_FROM_S:g} s, end) (max over joints) "
                                f"smaller than with Γ_w = {t2['gamma_w'][0]:g} (setting 1).",
              alternatives=("threshold_rad", "band_stat"), numbers=sens_numbers("gamma_w", gw_lab), paper=gw_paper),
        Claim(id="sens_gamma_w_values", section="3.2 / Fig. 8(a)",
              words="When the value of Γ_w is small, the error convergence speed is slow, about 0.14 s before "
                    "convergence. And the fluctuation range of steady-state error is large, within ±0.1×10⁻³ rad. … "
                    "It completes convergence in about 0.07 s … However, when Γ_w is too large, the steady-state "
                    "error fluctuates, with a range of ±0.3×10⁻⁴ rad.",
              reading="Small Γ_w is setting 1, large and too large setting 3 (Table 2 has three settings).",
              experiment="sensitivity", metrics=("convergence_time_s", "band"), rule=gamma_w_values,
              rule_text=lambda: f"Setting 1's convergence time is within a factor {_g(MAGNITUDE_FACTOR)} of "
                                f"{_SP['gamma_w_small']['convergence_time_s']:g} s and setting 3's of "
                                f"{_SP['gamma_w_large']['convergence_time_s']:g} s; setting 1's band is within "
                                f"{tag(_SP['gamma_w_small']['band_rad'])} rad ({_bound_text()}); setting 3's band is "
                                f"within a factor {_g(MAGNITUDE_FACTOR)} of {tag(_SP['gamma_w_large']['band_rad'])} rad.",
              alternatives=("threshold_rad", "band_stat", "bound_reading"),
              numbers=sens_numbers("gamma_w", gw_lab), paper=gw_paper),
        Claim(id="sens_gamma_w_too_large", section="3.2 / Fig. 8(a)",
              words="However, when Γ_w is too large, the steady-state error fluctuates, with a range of ±0.3×10⁻⁴ "
                    "rad. It shows that different Γ_w values will affect controller tracking performance, and this "
                    "value should not be too large.",
              reading="Table 2 has no setting beyond setting 3: “too large” as the steady-state band growing again "
                      "from setting 2 to setting 3.",
              experiment="sensitivity", metrics=("band",), rule=too_large,
              rule_text=lambda: f"The band over [{SENSITIVITY_BAND_FROM_S:g} s, end) (max over joints) with Γ_w = "
                                f"{t2['gamma_w'][2]:g} (setting 3) is larger than with {t2['gamma_w'][1]:g} (setting 2).",
              alternatives=("band_stat",), numbers=sens_numbers("gamma_w", (("band", "band [rad]"),)),
              paper={"band [rad], setting 3": _SP["gamma_w_large"]["band_rad"]}),
        Claim(id="sens_gamma_c", section="3.2 / Fig. 8(b)",
              words="The value of Γ_c, Γ_k is too small (case 3), and the tracking error is relatively large. Within "
                    "1-2 s, the maximum error is 0.9×10⁻⁴ rad, and the error difference of other values is not large.",
              experiment="sensitivity", metrics=("max_e_1_2s",), rule=gamma_c,
              rule_text=lambda: f"With Γ_c = Γ_κ = {t2['gamma_c'][2]:g} (setting 3) max |e| over {_w(GAMMA_C_WINDOW_S)} "
                                f"(max over joints) is larger than with {t2['gamma_c'][0]:g} and {t2['gamma_c'][1]:g}.",
              numbers=sens_numbers("gamma_c", (("max_e_1_2s", "max |e| over 1–2 s [rad]"),)),
              paper={"max |e| over 1–2 s [rad], setting 3": _SP["gamma_c_small"]["max_error_rad"]}),
        Claim(id="sens_gamma_c_value", section="3.2 / Fig. 8(b)",
              words="Within 1-2 s, the maximum error is 0.9×10⁻⁴ rad …",
              experiment="sensitivity", metrics=("max_e_1_2s",), rule=gamma_c_value,
              rule_text=lambda: f"With Γ_c = Γ_κ = {t2['gamma_c'][2]:g} (setting 3) max |e| over {_w(GAMMA_C_WINDOW_S)} "
                                f"is within a factor {_g(MAGNITUDE_FACTOR)} of "
                                f"{tag(_SP['gamma_c_small']['max_error_rad'])} rad.",
              numbers=lambda v: {"max |e| over 1–2 s [rad], setting 3":
                                 (rows(v, "gamma_c")[2].get("max_e_1_2s") if len(rows(v, "gamma_c")) == 3 else None)},
              paper={"max |e| over 1–2 s [rad], setting 3": _SP["gamma_c_small"]["max_error_rad"]}),
    ]


def _rect(**kw) -> Claim:
    return Claim(experiment="rectangle", alternatives=_RECT_ALTS + kw.pop("extra_alternatives", ()), **kw)


def _per_planner(key: str, label: str) -> Callable:
    return lambda v: {f"{m}: {label}": _pm(v, m, key) for m in PLANNERS}


def _rect_joint1_claims() -> list[Claim]:
    """Fig. 4: joint 1 over the rectangle's first second."""
    def change(v):
        c = {m: _pm(v, m, "joint1_displacement_change_rad") for m in PLANNERS}
        if None in c.values():
            return None
        return _all(lt(c["bspline5"], c["quintic"]), lt(c["quintic"], c["cubic"]),
                    *(at_magnitude(c[m], _PR["joint1_displacement_change_rad"][m]) for m in PLANNERS))

    def vel(v):
        b = {m: _pm(v, m, "joint1_velocity_band_rad_s") for m in PLANNERS}
        if None in b.values():
            return None
        return _all(_largest(b, "cubic"), lt(b["bspline5"], b["cubic"]),
                    *(v.bound(b[m], _PR["joint1_velocity_band_rad_s"][m]) for m in ("cubic", "bspline5")))

    return [
        _rect(id="plan_joint1_change",
              words="When the cubic polynomial is used for trajectory planning, the angular displacement change of "
                    "joint 1 is 0.26 rad. The change of joint angular displacement in quintic polynomial trajectory "
                    "planning is 0.24 rad. The angular displacement variation of 5-B interpolation trajectory "
                    "planning is 0.22 rad.", section="3.1 / Fig. 4(a)",
              rule=change, rule_text=lambda: f"Joint 1's displacement change over the first second is smallest for "
                                             f"5-B and largest for the cubic, each within {_g(MAGNITUDE_FACTOR)}× of "
                                             "the paper's.",
              numbers=_per_planner("joint1_displacement_change_rad", "joint-1 change [rad]"),
              paper={f"{m}: joint-1 change [rad]": _PR["joint1_displacement_change_rad"][m] for m in PLANNERS},
              metrics=("joint1_displacement_change_rad",)),
        _rect(id="plan_joint1_velocity",
              words="From the angular velocity curve in Fig. 4(b), the curve of cubic polynomial has the largest "
                    "movement amplitude and moves within ± 0.3 rad/s. … However, the motion trajectory of 5-B "
                    "interpolation method is smoother, the motion amplitude is smaller, and it moves within ± 0.2 "
                    "rad/s.", section="3.1 / Fig. 4(b); Sec. 4, conclusion 1",
              rule=vel, rule_text=lambda: "Joint 1's max |dq1| over the first second is largest for the cubic (above "
                                          "the quintic's and 5-B's), and the cubic's and 5-B's are within the paper's "
                                          f"bounds; {_bound_text()}.",
              numbers=_per_planner("joint1_velocity_band_rad_s", "joint-1 max |dq1| [rad/s]"),
              paper={f"{m}: joint-1 max |dq1| [rad/s]": v for m, v in _PR["joint1_velocity_band_rad_s"].items()},
              metrics=("joint1_velocity_band_rad_s",), extra_alternatives=("bound_reading",)),
    ]


def _rect_smoothness_claim() -> Claim:
    """Fig. 4: 5-B's curve the smoothest."""
    def smooth(v):
        j2 = {m: _pm(v, m, "jerk_squared_integral_total") for m in PLANNERS}
        jm = {m: _jerk_max(v, m) for m in PLANNERS}
        return _all(_smallest(j2, "bspline5"), _smallest(jm, "bspline5"))

    return (
        _rect(id="plan_smoothest",
              words="From the change amount and curve smoothness, the curve obtained by 5-B interpolation method is "
                    "smoother and the number of mutation points is the least.", section="3.1 / Fig. 4",
              reading="Smoother as the smallest ∫ jerk² dt and max |jerk|; a mutation point as a jump of the "
                      "acceleration (an impulse of jerk).",
              rule=smooth,
              rule_text=lambda: f"5-B has the smallest ∫ jerk² dt (sum over joints) and the smallest max |jerk|; a "
                                f"planner whose acceleration jumps by more than {ACC_JUMP_TOL:g} rad/s² at a "
                                "breakpoint of its pieces (one-sided values, exact) has a jerk impulse there "
                                "(max |jerk| = ∞).",
              numbers=lambda v: {**{f"{m}: ∫ jerk² dt": _pm(v, m, "jerk_squared_integral_total") for m in PLANNERS},
                                 **{f"{m}: max |jerk| [rad/s³]": _jerk_max(v, m) for m in PLANNERS},
                                 **{f"{m}: largest acceleration jump [rad/s²]":
                                    _pm(v, m, "max_acceleration_jump_rad_s2") for m in PLANNERS}},
              metrics=("jerk_squared_integral_total", "max_jerk_max", "max_acceleration_jump_rad_s2"))
    )


def _rect_cartesian_claims() -> list[Claim]:
    """Fig. 5 and Sec. 3.1: the planners' max Cartesian errors."""
    def cart(v):
        return _smallest({m: _pm(v, m, "max_cartesian_error_cm") for m in PLANNERS}, "bspline5")

    def cart_values(v):
        return _all(*(at_magnitude(_pm(v, m, "max_cartesian_error_cm"), _PR["max_cartesian_error_cm"][m])
                      for m in PLANNERS))

    def degree(v):
        a, b = _pm(v, "quintic", "max_cartesian_error_cm"), _pm(v, "cubic", "max_cartesian_error_cm")
        return None if None in (a, b) else lt(a, b)

    cart_n = _per_planner("max_cartesian_error_cm", "max Cartesian error [cm]")
    cart_p = {f"{m}: max Cartesian error [cm]": _PR["max_cartesian_error_cm"][m] for m in PLANNERS}
    return [
        _rect(id="plan_min_cartesian",
              words="The trajectory error of the research method planning is the smallest, and its maximum value is "
                    "0.026 cm.", section="3.1 / Fig. 5; Sec. 4, conclusion 1", rule=cart,
              rule_text=lambda: "5-B's max Cartesian error over the 200 sample instants is the smallest of the three "
                                "planners.",
              numbers=cart_n, paper=cart_p, metrics=("max_cartesian_error_cm",)),
        _rect(id="plan_cartesian_values",
              words="Through the comparison between Fig. 5, the trajectory error of cubic polynomial programming is "
                    "the highest, and its maximum error value is 0.037 cm. While it is 0.028 cm in the trajectory "
                    "error of quintic polynomial programming. The trajectory error of the research method planning "
                    "is the smallest, and its maximum value is 0.026 cm.",
              section="3.1 / Fig. 5", rule=cart_values,
              rule_text=lambda: f"Each planner's max Cartesian error is within a factor {_g(MAGNITUDE_FACTOR)} of the "
                                "paper's.",
              numbers=cart_n, paper=cart_p, metrics=("max_cartesian_error_cm",)),
        _rect(id="plan_degree",
              words="In the polynomial programming method, the higher the degree, the smaller the planning path error.",
              section="3.1", rule=degree, rule_text=lambda: "The quintic's max Cartesian error is below the cubic's.",
              numbers=_per_planner("max_cartesian_error_cm", "max Cartesian error [cm]"), paper=cart_p,
              metrics=("max_cartesian_error_cm",)),
    ]


def _rect_table1_claims() -> list[Claim]:
    """Table 1: the mean joint errors against the ideal trajectory."""
    def mean_err(v):
        p = {m: _mean_max(v, m, "mean_position_error_rad") for m in PLANNERS}
        q = {m: _mean_max(v, m, "mean_velocity_error_rad_s") for m in PLANNERS}
        return _all(_smallest(p, "bspline5"), _smallest(q, "bspline5"))

    def bounds(v):
        return _all(v.bound(_mean_max(v, "bspline5", "mean_position_error_rad"),
                            _T1["bspline5_position_error_bound_rad"]),
                    v.bound(_mean_max(v, "bspline5", "mean_velocity_error_rad_s"),
                            _T1["bspline5_velocity_error_bound_rad_s"]))

    mean_n = lambda v: {**{f"{m}: max |mean position error| [rad]": _mean_max(v, m, "mean_position_error_rad")  # noqa: E731
                           for m in PLANNERS},
                        **{f"{m}: max |mean velocity error| [rad/s]": _mean_max(v, m, "mean_velocity_error_rad_s")
                           for m in PLANNERS}}
    t1 = published.table1()
    mean_p = {**{f"{m}: max |mean position error| [rad]": max(abs(x) for x in t1["mean_position_error_rad"][m])
                 for m in PLANNERS},
              **{f"{m}: max |mean velocity error| [rad/s]": max(abs(x) for x in t1["mean_velocity_error_rad_s"][m])
                 for m in PLANNERS}}
    return [
        _rect(id="plan_mean_errors",
              words="The average error of the research method is the smallest, …", section="3.1 / Table 1",
              rule=mean_err,
              rule_text=lambda: "5-B has the smallest max over joints of |mean position error| and of |mean velocity "
                                "error| against the ideal joint trajectory.",
              numbers=mean_n, paper=mean_p, metrics=("mean_position_error_rad", "mean_velocity_error_rad_s")),
        _rect(id="plan_table1_bounds",
              words="… the position error is not more than 0.10 rad, and the maximum speed error is 0.09 rad/s.",
              section="3.1 / Table 1; Sec. 4, conclusion 2", rule=bounds,
              reading="Both numbers as bounds on 5-B's max over joints of |mean error|.",
              rule_text=lambda: f"5-B's max |mean position error| is within {_T1['bspline5_position_error_bound_rad']:g} "
                                f"rad and its max |mean velocity error| within "
                                f"{_T1['bspline5_velocity_error_bound_rad_s']:g} rad/s; {_bound_text()}.",
              numbers=lambda v: {"bspline5: max |mean position error| [rad]":
                                 _mean_max(v, "bspline5", "mean_position_error_rad"),
                                 "bspline5: max |mean velocity error| [rad/s]":
                                 _mean_max(v, "bspline5", "mean_velocity_error_rad_s")},
              paper={"bspline5: max |mean position error| [rad]": _T1["bspline5_position_error_bound_rad"],
                     "bspline5: max |mean velocity error| [rad/s]": _T1["bspline5_velocity_error_bound_rad_s"]},
              metrics=("mean_position_error_rad", "mean_velocity_error_rad_s"), extra_alternatives=("bound_reading",)),
    ]


def _rect_claims() -> list[Claim]:
    """Sec. 3.1, in the paper's order."""
    return _rect_joint1_claims() + [_rect_smoothness_claim()] + _rect_cartesian_claims() + _rect_table1_claims()


#: Every claim, the paper's first in the paper's order, then our extensions.
CLAIMS: tuple[Claim, ...] = tuple(_rect_claims() + _sens_claims() + _band_claims() + _load_claims())
