"""The paper's claims as data, each decided by a rule under every accepted alternative.

:data:`CLAIMS` is the one table: for each claim its id, the paper's words and section,
its kind (:data:`PAPER` or :data:`EXTENSION`, ours, listed apart and never counted), the
metrics it reads, its rule, the alternatives a careful reader would accept for our
choices (:data:`AXES`), and ``cannot_fail``, the reason a rule cannot fail by
construction (such a claim is said to be so, not counted as confirmed). Every rule's
text is generated from the constants that compute it.

:func:`judge` takes the assembled results of :mod:`armtrack.experiments.reproduce` and
returns one :class:`ClaimResult` per claim. A claim is re-decided under each combination
of its alternatives and, for the friction-step and load-change claims, over the seeded
draws at tuned gains: *confirmed* if it holds in at least :data:`SHARE_CONFIRMED` of the
draws under every alternative, *not confirmed* if in at most :data:`SHARE_REJECTED` under
every alternative, otherwise *inconclusive*, naming the choice under which it flips. A
planning or sensitivity claim (no draws) is decided over its alternatives alone. The
same claims at the shared gains (one run each) are decided beside, not counted.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import asdict, dataclass, field
from typing import Callable

import numpy as np

from armtrack.experiments import published

__all__ = [
    "MAGNITUDE_FACTOR", "ORDER_TOLERANCE_REL", "ACC_JUMP_TOL", "BAND_STATS", "CONVERGENCE_THRESHOLDS_RAD",
    "RECOVERY_THRESHOLDS_RAD", "IK_BRANCHES", "SHARE_CONFIRMED", "SHARE_REJECTED", "PAPER", "EXTENSION",
    "CONFIRMED", "NOT_CONFIRMED", "INCONCLUSIVE", "CANNOT_FAIL", "NOT_JUDGED", "VERDICTS",
    "Claim", "Outcome", "Number", "Decision", "ClaimResult", "CLAIMS", "AXES", "magnitude_rule_text",
    "judge", "count", "as_dicts",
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
#: The two valid IK branches of the rectangle, with how each is seeded.
IK_BRANCHES = {
    "elbow-up": "seeded from the home q = 0 (the paper's p0 = 0; our default)",
    "elbow-down": "seeded from the elbow-up first solution with the elbow flipped (q2 + q3, −q3)",
}
#: Counted verdict: confirmed at or above this share of draws under every alternative ...
SHARE_CONFIRMED = 0.95
#: ... not confirmed at or below this share under every alternative.
SHARE_REJECTED = 0.05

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
CONFIRMED, NOT_CONFIRMED, INCONCLUSIVE = "confirmed", "not confirmed", "inconclusive"
CANNOT_FAIL, NOT_JUDGED = "cannot fail", "not judged"
VERDICTS = (CONFIRMED, NOT_CONFIRMED, INCONCLUSIVE, CANNOT_FAIL, NOT_JUDGED)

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


def within_bound(ours, bound) -> bool | None:
    if ours is None:
        return None
    return ours <= MAGNITUDE_FACTOR * bound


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
}


def _axis_values(axis: str, d: dict) -> tuple:
    if axis == "spacing_cm":
        return tuple(d["spacing_study"]["spacings_cm"])
    return AXES[axis][1]


def _alt_label(alt: dict) -> str:
    parts = []
    for k, v in alt.items():
        if k == "spacing_cm":
            parts.append(f"{v:g} cm spacing")
        elif k == "band_stat":
            parts.append(f"band = {v}")
        elif k == "threshold_rad":
            parts.append(f"threshold {tag(v)} rad")
        elif k == "recovery_rad":
            parts.append(f"recovery within {tag(v)} rad")
        else:
            parts.append(str(v))
    return ", ".join(parts) or "the rule as stated"


# ----------------------------------------------------------------------------- views
class View:
    """The numbers a rule reads under one alternative (and one draw): ``m(who, metric)``
    resolves our generic metric names (``band``, ``convergence_time_s``...) to the stored
    one the alternative picks."""

    def __init__(self, values: dict, alt: dict):
        self.values, self.alt = values, alt

    def name(self, metric: str) -> str:
        head, dot, joint = metric.partition(".")
        if head == "band":
            head = BAND_STATS[self.alt.get("band_stat", "max")]
        elif head == "convergence_time_s":
            head = f"convergence_time_s@{tag(self.alt.get('threshold_rad', 1e-3))}"
        elif head == "recovery_s":
            head = f"recovery_s@{tag(self.alt.get('recovery_rad', 5e-6))}"
        return head + dot + joint

    def m(self, who, metric: str):
        v = self.values.get(who)
        if v is None:
            return None
        return v.get(self.name(metric))


# ----------------------------------------------------------------------------- the table
@dataclass(frozen=True)
class Claim:
    """One claim of the paper (or one of ours), as data.

    Attributes
    ----------
    id, section : str
    words : the paper's words (abridged only where it repeats itself)
    kind : :data:`PAPER` or :data:`EXTENSION`
    experiment : ``rectangle`` | ``sensitivity`` | ``friction_step`` | ``load_change``
    metrics : the metrics the rule reads (our generic names)
    rule : ``View -> bool | None`` (None: a number it needs is missing)
    rule_text : ``() -> str``, generated from the constants ``rule`` uses
    alternatives : axes of :data:`AXES` the claim is re-decided over
    numbers : ``View -> {label: value}``, what the page shows beside the paper's
    paper : ``{label: the paper's number}`` for the same labels
    cannot_fail : why the rule cannot fail by construction ("" if it can)
    """

    id: str
    section: str
    words: str
    kind: str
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
    return None if x is None else x.get(key)


def _mean_max(v, m, key):
    x = _pm(v, m, key)
    return None if x is None else max(abs(a) for a in x)


def _jerk_max(v, m):
    x = v.values.get(m)
    if x is None:
        return None
    return math.inf if x.get("max_acceleration_jump_rad_s2", 0.0) > ACC_JUMP_TOL else x["max_jerk_max"]


def _smallest(vals: dict, who) -> bool | None:
    if any(x is None for x in vals.values()):
        return None
    return all(lt(vals[who], x) for k, x in vals.items() if k != who)


_RECT_ALTS = ("ik_branch", "spacing_cm")
_PR = published.rectangle()
_T1 = published.table1()["summary"]
_SP = published.sensitivity()
_FB = published.friction_bands()
_T3 = published.table3()
_FR = published.fnn_response()


def _rect(cid, words, section, rule, text, numbers, paper, metrics, cannot_fail=""):
    return Claim(cid, section, words, PAPER, "rectangle", metrics, rule, text, _RECT_ALTS, numbers, paper, cannot_fail)


def _band_claims() -> list[Claim]:
    def smallest(v):
        return _all(*(_smallest({c: v.m(c, f"band.j{j}") for c in FOUR}, "afnnc") for j in (1, 2)))

    def band_mag(v):
        return within_bound(v.m("afnnc", "band"), max(_FB["afnnc"]))

    def order(v):
        j1 = {c: v.m(c, "band.j1") for c in FOUR}
        j2 = {c: v.m(c, "band.j2") for c in FOUR}
        if None in j1.values() or None in j2.values():
            return None
        want2 = sorted(FOUR, key=lambda c: _FB[c][1])
        ok2 = all(lt(j2[a], j2[b]) for a, b in zip(want2, want2[1:]))
        ok1 = lt(j1["afnnc"], j1["rbf"]) and lt(j1["rbf"], j1["ntsm"]) and lt(j1["rbf"], j1["smc"])
        return ok1 and ok2

    def faster(v):
        a, r = v.m("afnnc", "recovery_s.j1"), v.m("rbf", "recovery_s.j1")
        if v.values.get("afnnc") is None or v.values.get("rbf") is None:
            return None
        return lt(a, r)

    bands = lambda v: {f"{published.paper_name(c)} band, joint {j} [rad]": v.m(c, f"band.j{j}")  # noqa: E731
                       for j in (1, 2) for c in FOUR}
    paper_b = {f"{published.paper_name(c)} band, joint {j} [rad]": _FB[c][j - 1] for j in (1, 2) for c in FOUR}
    want2 = " < ".join(published.paper_name(c) for c in sorted(FOUR, key=lambda c: _FB[c][1]))
    return [
        Claim("fric_afnnc_smallest", "3.3 / Fig. 9",
              "It shows that the performance of AFNNC controller studied is better: its error fluctuates within "
              "±0.2×10⁻⁵ rad on both joints, RBF's within ±0.2×10⁻⁴ (joint 1) and ±0.3×10⁻⁴ rad (joint 2); NTS "
              "and MAC have a wider error range.",
              PAPER, "friction_step", ("band.j1", "band.j2"), smallest,
              lambda: f"On each joint AFNNC's band after the step (over [{FRICTION_BAND_FROM_S:g} s, end)) is below RBF's, "
                      "NTS's and MAC's.",
              ("band_stat",), bands, paper_b),
        Claim("fric_afnnc_band", "3.3 / Fig. 9; Sec. 4, conclusion 4",
              "Its track tracking error mainly fluctuates in the range of ±0.2×10⁻⁵ rad.",
              PAPER, "friction_step", ("band",), band_mag,
              lambda: f"AFNNC's band after the step (max over joints) is at most {_g(MAGNITUDE_FACTOR)}× the paper's "
                      f"{tag(max(_FB['afnnc']))} rad (a bound).",
              ("band_stat",), lambda v: {"AFNNC band, max over joints [rad]": v.m("afnnc", "band")},
              {"AFNNC band, max over joints [rad]": max(_FB["afnnc"])}),
        Claim("fric_order", "3.3 / Fig. 9",
              "For joint 2 ... AFNNC ±0.2×10⁻⁵ rad, RBF ±0.3×10⁻⁴ rad, NTS ±0.4×10⁻⁴ rad and MAC ±0.35×10⁻⁴ rad; "
              "for joint 1 RBF ±0.2×10⁻⁴ rad, NTS and MAC wider.",
              PAPER, "friction_step", ("band.j1", "band.j2"), order,
              lambda: f"Our bands order joint 2 as {want2} and joint 1 as AFNNC < RBF < each of NTS and MAC.",
              ("band_stat",), bands, paper_b),
        Claim("fric_afnnc_faster_than_rbf", "3.3 / Fig. 9(a)",
              "For joint 1, when the friction coefficient changes abruptly, the convergence speed of AFNNC is "
              "faster than that of RBF controller.",
              PAPER, "friction_step", ("recovery_s.j1",), faster,
              lambda: "AFNNC's recovery time on joint 1 (from the step until |e1| stays below the recovery threshold; "
                      "never = ∞) is shorter than RBF's.",
              ("recovery_rad",), lambda v: {f"{published.paper_name(c)} recovery, joint 1 [s after the step]":
                                            v.m(c, "recovery_s.j1") for c in ("afnnc", "rbf")}),
    ]


_COLS = (("jump_5s", 0, "jump error at the first load jump"), ("jump_17s", 1, "jump error at the second load jump"),
         ("steady_state", 2, "steady-state error"))


def _load_claims() -> list[Claim]:
    def lowest(v):
        out = []
        for k, _, _ in _COLS:
            vals = {c: v.m(c, k) for c in FOUR}
            out.append(_smallest(vals, "afnnc"))
        return _all(*out)

    def values(v):
        return _all(*(at_magnitude(v.m("afnnc", k), _T3["afnnc"][i]) for k, i, _ in _COLS))

    def fnn(v):
        return _all(*(within_bound(v.m("afnnc", k), _FR["response_time_s"])
                      for k in ("approx_response_5s", "approx_response_17s")))

    def fnn_rbf(v):
        if v.values.get("afnnc") is None or v.values.get("rbf") is None:
            return None
        return all(lt(v.m("afnnc", k), v.m("rbf", k)) for k in ("approx_response_5s", "approx_response_17s"))

    t3 = lambda v: {f"{published.paper_name(c)} {lab} [rad]": v.m(c, k) for k, _, lab in _COLS for c in FOUR}  # noqa: E731
    t3p = {f"{published.paper_name(c)} {lab} [rad]": _T3[c][i] for k, i, lab in _COLS for c in FOUR}
    resp = lambda v: {f"{published.paper_name(c)} response after jump {i} [s]": v.m(c, k)  # noqa: E731
                      for c in ("afnnc", "rbf") for i, k in ((1, "approx_response_5s"), (2, "approx_response_17s"))}
    out = [
        Claim("load_table3", "3.3 / Table 3",
              "The jump error of AFNNC is 2×10⁻⁴ rad when t = 5 s, and 0.6×10⁻³ rad when t = 17 s, which is lower "
              "than RBF. Its steady-state error is 0.5×10⁻⁴ rad ... The jump error and steady-state error of NTS "
              "and MAC are much larger than that of AFNNC.",
              PAPER, "load_change", tuple(k for k, _, _ in _COLS), lowest,
              lambda: "In each Table 3 column (both jump errors and the steady-state error, max over joints) AFNNC is "
                      "below RBF, NTS and MAC.", (), t3, t3p),
        Claim("load_afnnc_values", "3.3 / Table 3",
              "AFNNC: jump error 2×10⁻⁴ rad at t = 5 s, 0.6×10⁻³ rad at t = 17 s, steady-state error 0.5×10⁻⁴ rad.",
              PAPER, "load_change", tuple(k for k, _, _ in _COLS), values,
              lambda: f"Each of AFNNC's three Table 3 numbers is within a factor {_g(MAGNITUDE_FACTOR)} of the paper's.", (),
              lambda v: {f"AFNNC {lab} [rad]": v.m("afnnc", k) for k, _, lab in _COLS},
              {f"AFNNC {lab} [rad]": _T3["afnnc"][i] for k, i, lab in _COLS}),
        Claim("fnn_response", "3.3 / Fig. 10(b); Sec. 4, conclusion 4",
              "The response time is within 0.03 s and the error range is ±2 Nm.",
              PAPER, "load_change", ("approx_response_5s", "approx_response_17s"), fnn,
              lambda: f"After each load jump AFNNC's response time (until |F − F̂| is back within "
                      f"±{_FR['error_band_nm']:g} N·m for 0.1 s, max over joints) is at most {_g(MAGNITUDE_FACTOR)} × "
                      f"{_FR['response_time_s']:g} s (a bound).", (), resp,
              {"AFNNC response after jump 1 [s]": _FR["response_time_s"],
               "AFNNC response after jump 2 [s]": _FR["response_time_s"]}),
        Claim("fnn_faster_than_rbf", "3.3 / Fig. 10(b)",
              "The approximation error curve of FNN converges faster and has less response time in case of sudden "
              "change [than RBF's].",
              PAPER, "load_change", ("approx_response_5s", "approx_response_17s"), fnn_rbf,
              lambda: "After each load jump AFNNC's response time is shorter than RBF's.", (), resp),
    ]
    for k, i, lab in _COLS:
        want = sorted(FOUR, key=lambda c: _T3[c][i])

        def full(v, k=k, want=want):
            vals = [v.m(c, k) for c in want]
            if None in vals:
                return None
            return all(lt(a, b) for a, b in zip(vals, vals[1:]))

        out.append(Claim(
            f"ext_table3_order_{k}", "3.3 / Table 3", f"Table 3's full order by {lab}: "
            + " < ".join(published.paper_name(c) for c in want) + " (the table's numbers; the text claims less).",
            EXTENSION, "load_change", (k,), full,
            lambda lab=lab, want=want: f"Sorting our {lab} gives " + " < ".join(published.paper_name(c) for c in want)
            + ".", (), lambda v, k=k, lab=lab: {f"{published.paper_name(c)} {lab} [rad]": v.m(c, k) for c in FOUR},
            {f"{published.paper_name(c)} {lab} [rad]": _T3[c][i] for c in FOUR}))
    return out


def _sens_claims() -> list[Claim]:
    def rows(v, row):
        return v.values.get(row) or []

    def barely(v, row):
        cells = rows(v, row)
        if len(cells) != 3:
            return None
        out = []
        for m in ("e1_mean_3s", "e2_mean_5s"):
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

    def gamma_c(v):
        cells = rows(v, "gamma_c")
        m = [c.get("max_e_1_2s") for c in cells]
        if len(m) != 3 or None in m:
            return None
        return lt(m[0], m[2]) and lt(m[1], m[2])

    def sens_numbers(row, metrics):
        def f(v):
            cells = rows(v, row)
            return {f"{lab}, setting {k + 1}": c.get(v.name(m)) for m, lab in metrics for k, c in enumerate(cells)}
        return f

    w_lab = (("e1_mean_3s", "mean |e1| over 3–3.3 s [rad]"), ("e2_mean_5s", "mean |e2| over 5–5.3 s [rad]"))
    wp = {f"{lab}, setting {k + 1}": x for (m, lab), key in zip(w_lab, ("w_init_mean_error_joint1_3_3p3s",
                                                                       "w_init_mean_error_joint2_5_5p3s"))
          for k, x in enumerate(_SP[key]["values"])}
    cp = {f"{lab}, setting {k + 1}": x for (m, lab), key in zip(w_lab, ("c_init_mean_error_fig7b_3_3p3s",
                                                                       "c_init_mean_error_fig7a_5_5p3s"))
          for k, x in enumerate(_SP[key]["values"])}
    t2 = published.table2()
    return [
        Claim("sens_w_init", "3.2 / Fig. 6",
              "The tracking error results obtained by selecting different FNN weight coefficient matrices are not "
              "different ... the weight coefficient matrix Ŵ(0) does not affect the controller performance "
              "obviously (Fig. 6: 0.2, 0.3, 0.2×10⁻⁵ rad on joint 1 over 3–3.3 s; 0.15, 0.25, 0.2×10⁻⁵ rad on "
              "joint 2 over 5–5.3 s).",
              PAPER, "sensitivity", ("e1_mean_3s", "e2_mean_5s"), lambda v: barely(v, "w_init"),
              lambda: f"Across the three Ŵ(0) settings (D, E, F) the largest mean |e1| over {_w(MEAN_WINDOW_J1_S)} and "
                      f"mean |e2| over {_w(MEAN_WINDOW_J2_S)} are each within {_g(MAGNITUDE_FACTOR)}× of the smallest.",
              (), sens_numbers("w_init", w_lab), wp),
        Claim("sens_c_init", "3.2 / Fig. 7",
              "The tracking error results of different initial values of Gausky function are not significantly "
              "different, and the overall trend is basically the same (Fig. 7: 0.2, 0.25, 0.2×10⁻⁵ rad; 0.25, "
              "0.33, 0.3×10⁻⁵ rad).",
              PAPER, "sensitivity", ("e1_mean_3s", "e2_mean_5s"), lambda v: barely(v, "c_init"),
              lambda: f"Across the three c(0)-with-κ(0) settings the largest mean |e1| over {_w(MEAN_WINDOW_J1_S)} and "
                      f"mean |e2| over {_w(MEAN_WINDOW_J2_S)} are each within {_g(MAGNITUDE_FACTOR)}× of the smallest.",
              (), sens_numbers("c_init", w_lab), cp,
              cannot_fail=f"Table 2's base Ŵ(0) is uniform (all {t2['w_init'][1]!r}: 10): the normalised firing "
                          "strengths sum to 1, so F̂(0) = 10 for every c(0) and κ(0); the three settings start from "
                          "the same estimate and differ only through the adaptation that follows."),
        Claim("sens_gamma_w", "3.2 / Fig. 8(a)",
              "When the value of Γ_w is small, the error convergence speed is slow, about 0.14 s before convergence, "
              "and the fluctuation range of steady-state error is large, within ±0.1×10⁻³ rad ... When Γ_w is "
              "large, its convergence speed is faster. It completes convergence in about 0.07 s, and has small "
              "steady-state error.",
              PAPER, "sensitivity", ("convergence_time_s", "band"), gamma_w,
              lambda: f"With Γ_w = {t2['gamma_w'][2]:g} (setting 3) the convergence time (until |e| stays below the "
                      f"threshold, max over joints) is shorter and the band over "
                      f"[{SENSITIVITY_BAND_FROM_S:g} s, end) (max over joints) "
                      f"smaller than with Γ_w = {t2['gamma_w'][0]:g} (setting 1).",
              ("threshold_rad", "band_stat"),
              sens_numbers("gamma_w", (("convergence_time_s", "convergence time [s]"), ("band", "band [rad]"))),
              {"convergence time [s], setting 1": _SP["gamma_w_small"]["convergence_time_s"],
               "convergence time [s], setting 3": _SP["gamma_w_large"]["convergence_time_s"],
               "band [rad], setting 1": _SP["gamma_w_small"]["band_rad"],
               "band [rad], setting 3": _SP["gamma_w_large"]["band_rad"]}),
        Claim("sens_gamma_c", "3.2 / Fig. 8(b)",
              "The value of Γ_c, Γ_κ is too small (case 3), and the tracking error is relatively large. Within 1–2 s, "
              "the maximum error is 0.9×10⁻⁴ rad, and the error difference of other values is not large.",
              PAPER, "sensitivity", ("max_e_1_2s",), gamma_c,
              lambda: f"With Γ_c = Γ_κ = {t2['gamma_c'][2]:g} (setting 3) max |e| over {_w(GAMMA_C_WINDOW_S)} (max over joints) "
                      f"is larger than with {t2['gamma_c'][0]:g} and {t2['gamma_c'][1]:g}.",
              (), sens_numbers("gamma_c", (("max_e_1_2s", "max |e| over 1–2 s [rad]"),)),
              {"max |e| over 1–2 s [rad], setting 3": _SP["gamma_c_small"]["max_error_rad"]}),
    ]


def _rect_claims() -> list[Claim]:
    def change(v):
        c = {m: _pm(v, m, "joint1_displacement_change_rad") for m in PLANNERS}
        if None in c.values():
            return None
        return _all(lt(c["bspline5"], c["quintic"]), lt(c["quintic"], c["cubic"]),
                    *(at_magnitude(c[m], _PR["joint1_displacement_change_rad"][m]) for m in PLANNERS))

    def vel(v):
        b = {m: _pm(v, m, "joint1_velocity_band_rad_s") for m in ("cubic", "bspline5")}
        if None in b.values():
            return None
        return _all(lt(b["bspline5"], b["cubic"]),
                    *(within_bound(b[m], _PR["joint1_velocity_band_rad_s"][m]) for m in ("cubic", "bspline5")))

    def smooth(v):
        j2 = {m: _pm(v, m, "jerk_squared_integral_total") for m in PLANNERS}
        jm = {m: _jerk_max(v, m) for m in PLANNERS}
        return _all(_smallest(j2, "bspline5"), _smallest(jm, "bspline5"))

    def cart(v):
        return _smallest({m: _pm(v, m, "max_cartesian_error_cm") for m in PLANNERS}, "bspline5")

    def cart_values(v):
        return _all(*(at_magnitude(_pm(v, m, "max_cartesian_error_cm"), _PR["max_cartesian_error_cm"][m])
                      for m in PLANNERS))

    def degree(v):
        a, b = _pm(v, "quintic", "max_cartesian_error_cm"), _pm(v, "cubic", "max_cartesian_error_cm")
        return None if None in (a, b) else lt(a, b)

    def mean_err(v):
        p = {m: _mean_max(v, m, "mean_position_error_rad") for m in PLANNERS}
        q = {m: _mean_max(v, m, "mean_velocity_error_rad_s") for m in PLANNERS}
        return _all(_smallest(p, "bspline5"), _smallest(q, "bspline5"))

    def bounds(v):
        return _all(within_bound(_mean_max(v, "bspline5", "mean_position_error_rad"),
                                 _T1["bspline5_position_error_bound_rad"]),
                    within_bound(_mean_max(v, "bspline5", "mean_velocity_error_rad_s"),
                                 _T1["bspline5_velocity_error_bound_rad_s"]))

    per = lambda key, lab: (lambda v: {f"{m}: {lab}": _pm(v, m, key) for m in PLANNERS})  # noqa: E731
    cart_n = per("max_cartesian_error_cm", "max Cartesian error [cm]")
    cart_p = {f"{m}: max Cartesian error [cm]": _PR["max_cartesian_error_cm"][m] for m in PLANNERS}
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
        _rect("plan_joint1_change",
              "When the cubic polynomial is used for trajectory planning, the angular displacement change of joint 1 "
              "is 0.26 rad ... quintic polynomial 0.24 rad ... 5-B interpolation 0.22 rad.", "3.1 / Fig. 4(a)",
              change, lambda: f"Joint 1's displacement change over the first second is smallest for 5-B and largest "
                              f"for the cubic, each within {_g(MAGNITUDE_FACTOR)}× of the paper's.",
              per("joint1_displacement_change_rad", "joint-1 change [rad]"),
              {f"{m}: joint-1 change [rad]": _PR["joint1_displacement_change_rad"][m] for m in PLANNERS},
              ("joint1_displacement_change_rad",)),
        _rect("plan_joint1_velocity",
              "The curve of cubic polynomial has the largest movement amplitude and moves within ±0.3 rad/s ... the "
              "motion trajectory of 5-B interpolation method is smoother, the motion amplitude is smaller, and it "
              "moves within ±0.2 rad/s.", "3.1 / Fig. 4(b); Sec. 4, conclusion 1",
              vel, lambda: f"Joint 1's max |dq1| over the first second is smaller for 5-B than for the cubic, and "
                           f"each is at most {_g(MAGNITUDE_FACTOR)}× the paper's bound.",
              per("joint1_velocity_band_rad_s", "joint-1 max |dq1| [rad/s]"),
              {f"{m}: joint-1 max |dq1| [rad/s]": v for m, v in _PR["joint1_velocity_band_rad_s"].items()},
              ("joint1_velocity_band_rad_s",)),
        _rect("plan_smoothest",
              "The curve obtained by 5-B interpolation method is smoother and the number of mutation points is the "
              "least.", "3.1 / Fig. 4", smooth,
              lambda: f"5-B has the smallest ∫ jerk² dt (sum over joints) and the smallest max |jerk|; a planner whose "
                      f"acceleration jumps by more than {ACC_JUMP_TOL:g} rad/s² at a via point has a jerk impulse "
                      "there (max |jerk| = ∞).",
              lambda v: {**{f"{m}: ∫ jerk² dt": _pm(v, m, "jerk_squared_integral_total") for m in PLANNERS},
                         **{f"{m}: max |jerk| [rad/s³]": _jerk_max(v, m) for m in PLANNERS}},
              {}, ("jerk_squared_integral_total", "max_jerk_max")),
        _rect("plan_min_cartesian",
              "The trajectory error of the research method planning is the smallest, and its maximum value is "
              "0.026 cm.", "3.1 / Fig. 5; Sec. 4, conclusion 1", cart,
              lambda: "5-B's max Cartesian error over the 200 sample instants is the smallest of the three planners.",
              cart_n, cart_p, ("max_cartesian_error_cm",)),
        _rect("plan_cartesian_values",
              "The trajectory error of cubic polynomial programming is the highest, and its maximum error value is "
              "0.037 cm. While it is 0.028 cm in the trajectory error of quintic polynomial programming ... 0.026 cm.",
              "3.1 / Fig. 5", cart_values,
              lambda: f"Each planner's max Cartesian error is within a factor {_g(MAGNITUDE_FACTOR)} of the paper's.",
              cart_n, cart_p, ("max_cartesian_error_cm",)),
        _rect("plan_degree",
              "In the polynomial programming method, the higher the degree, the smaller the planning path error.",
              "3.1", degree, lambda: "The quintic's max Cartesian error is below the cubic's.",
              per("max_cartesian_error_cm", "max Cartesian error [cm]"), cart_p, ("max_cartesian_error_cm",)),
        _rect("plan_mean_errors",
              "The average error of the research method is the smallest.", "3.1 / Table 1", mean_err,
              lambda: "5-B has the smallest max over joints of |mean position error| and of |mean velocity error| "
                      "against the ideal joint trajectory.", mean_n, mean_p,
              ("mean_position_error_rad", "mean_velocity_error_rad_s")),
        _rect("plan_table1_bounds",
              "The position error is not more than 0.10 rad, and the maximum speed error is 0.09 rad/s.",
              "3.1 / Table 1; Sec. 4, conclusion 2", bounds,
              lambda: f"5-B's max |mean position error| is at most {_g(MAGNITUDE_FACTOR)} × "
                      f"{_T1['bspline5_position_error_bound_rad']:g} rad and its max |mean velocity error| at most "
                      f"{_g(MAGNITUDE_FACTOR)} × {_T1['bspline5_velocity_error_bound_rad_s']:g} rad/s (bounds).",
              lambda v: {"bspline5: max |mean position error| [rad]": _mean_max(v, "bspline5", "mean_position_error_rad"),
                         "bspline5: max |mean velocity error| [rad/s]":
                             _mean_max(v, "bspline5", "mean_velocity_error_rad_s")},
              {"bspline5: max |mean position error| [rad]": _T1["bspline5_position_error_bound_rad"],
               "bspline5: max |mean velocity error| [rad/s]": _T1["bspline5_velocity_error_bound_rad_s"]},
              ("mean_position_error_rad", "mean_velocity_error_rad_s")),
    ]


#: Every claim, the paper's first in the paper's order, then our extensions.
CLAIMS: tuple[Claim, ...] = tuple(_rect_claims() + _sens_claims() + _band_claims() + _load_claims())


# ----------------------------------------------------------------------------- results
@dataclass(frozen=True)
class Outcome:
    """The claim under one alternative: ``share`` of the draws in which it holds (1 or 0
    for a single run; None: not computed), over ``n`` draws."""

    alternative: dict
    label: str
    share: float | None
    n: int


@dataclass(frozen=True)
class Number:
    """One number beside the paper's: ``ours`` (a single run) or the median over draws with
    the 2.5–97.5 % range over draws (``low``, ``high``)."""

    label: str
    paper: float | None
    ours: float | None
    low: float | None = None
    high: float | None = None


@dataclass(frozen=True)
class Decision:
    """A verdict and how it was reached: every alternative's outcome, and the flip."""

    verdict: str
    outcomes: tuple
    flips: str
    basis: str  # "draws at tuned gains", "one run at the shared gains", "alternatives"
    numbers: tuple
    numbers_under: str  # the alternative the numbers are shown under


@dataclass(frozen=True)
class ClaimResult:
    id: str
    section: str
    words: str
    kind: str
    experiment: str
    metrics: tuple
    rule: str
    alternatives: dict
    cannot_fail: str
    verdict: str
    decision: Decision
    shared: Decision | None
    evidence: tuple


def _decide(outcomes: list[Outcome]) -> tuple[str, str]:
    shares = [o.share for o in outcomes if o.share is not None]
    if not shares:
        return NOT_JUDGED, "a run it needs failed or a number is missing"
    missing = [o.label for o in outcomes if o.share is None]
    if all(s >= SHARE_CONFIRMED for s in shares):
        v = CONFIRMED
    elif all(s <= SHARE_REJECTED for s in shares):
        v = NOT_CONFIRMED
    else:
        v = INCONCLUSIVE
    flips = ""
    if v == INCONCLUSIVE:
        def txt(o):
            return o.label if o.n <= 1 else f"{o.label} ({100 * o.share:.0f} % of {o.n} draws)"
        holds = [txt(o) for o in outcomes if o.share is not None and o.share >= SHARE_CONFIRMED]
        fails = [txt(o) for o in outcomes if o.share is not None and o.share <= SHARE_REJECTED]
        mixed = [txt(o) for o in outcomes if o.share is not None and SHARE_REJECTED < o.share < SHARE_CONFIRMED]
        parts = []
        if holds:
            parts.append("holds under " + "; ".join(holds))
        if fails:
            parts.append("fails under " + "; ".join(fails))
        if mixed:
            parts.append("undecided over the draws under " + "; ".join(mixed))
        flips = ", ".join(parts)
    if missing:
        flips = (flips + "; " if flips else "") + "not computed under " + "; ".join(missing)
    return v, flips


def _alternatives(claim: Claim, d: dict) -> list[dict]:
    axes = [(a, _axis_values(a, d)) for a in claim.alternatives]
    return [dict(zip([a for a, _ in axes], combo)) for combo in itertools.product(*[v for _, v in axes])]


def _default_alt(claim: Claim, d: dict) -> dict:
    out = {}
    for a in claim.alternatives:
        vals = _axis_values(a, d)
        out[a] = AXES[a][2] if AXES[a][2] in vals else vals[0]
    return out


def _experiment_views(claim: Claim, d: dict, alt: dict, variant: str) -> list[dict] | None:
    """The values one rule reads under ``alt``: a list (one per draw; one for a single run)."""
    exp = claim.experiment
    if exp == "rectangle":
        r = d["rectangle_branches"].get(alt["ik_branch"], {}).get(_g(alt["spacing_cm"]))
        return [r] if r is not None else [{}]
    if exp == "sensitivity":
        return [{row: [c.get("metrics", {}) if c.get("status") in ("ok", "limits_exceeded") else {}
                       for c in cells] for row, cells in d["sensitivity"]["rows"].items()}]
    if variant == "shared":
        runs = d[exp]["runs"]
        return [{c: (r["metrics"] if r.get("status") in ("ok", "limits_exceeded") else None) for c, r in runs.items()}]
    draws = d.get("draws", {}).get(exp)
    if not draws:
        return None
    n = d["draws"]["n"]
    return [{c: (rs[i]["metrics"] if i < len(rs) and rs[i]["status"] in ("ok", "limits_exceeded") else None)
             for c, rs in draws["runs"].items()} for i in range(n)]


def _numbers(claim: Claim, views: list[dict], alt: dict) -> tuple:
    per = [claim.numbers(View(v, alt)) for v in views]
    if not per:
        return ()
    out = []
    for label in per[0]:
        vals = [p.get(label) for p in per]
        vals = [x for x in vals if x is not None and math.isfinite(x)]
        paper = claim.paper.get(label)
        if len(per) == 1:
            out.append(Number(label, paper, vals[0] if vals else None))
        elif vals:
            lo, med, hi = np.percentile(vals, [2.5, 50.0, 97.5])
            out.append(Number(label, paper, float(med), float(lo), float(hi)))
        else:
            out.append(Number(label, paper, None))
    return tuple(out)


def _decision(claim: Claim, d: dict, variant: str) -> Decision | None:
    outcomes = []
    for alt in _alternatives(claim, d):
        views = _experiment_views(claim, d, alt, variant)
        if views is None:
            return None
        res = [claim.rule(View(v, alt)) for v in views]
        known = [r for r in res if r is not None]
        share = (sum(bool(r) for r in known) / len(known)) if known else None
        outcomes.append(Outcome(alt, _alt_label(alt), share, len(known)))
    verdict, flips = _decide(outcomes)
    alt = _default_alt(claim, d)
    views = _experiment_views(claim, d, alt, variant) or [{}]
    basis = {"rectangle": "its alternatives", "sensitivity": "its alternatives"}.get(claim.experiment)
    if basis is None:
        basis = "one run at the shared gains" if variant == "shared" else \
            f"{d['draws']['n']} draws at {'placeholder' if d['tuned']['placeholder'] else 'tuned'} gains"
    return Decision(verdict, tuple(outcomes), flips, basis, _numbers(claim, views, alt), _alt_label(alt))


# ----------------------------------------------------------------------------- evidence
def _evidence(claim: Claim, res: Decision, d: dict) -> tuple:
    """What our runs say about a claim that is not confirmed, once, for this claim."""
    if res.verdict == CONFIRMED:
        return ()
    ev = []
    cid = claim.id
    if cid == "plan_joint1_change":
        ch = {m: d["rectangle"]["methods"][m]["joint1_displacement_change_rad"] for m in PLANNERS}
        if max(ch.values()) - min(ch.values()) <= ORDER_TOLERANCE_REL * max(ch.values()):
            ev.append(f"All three planners give the same change ({fmt(ch['cubic'], 4)} rad): over the first second "
                      "joint 1 reaches its extremes at waypoints, which every planner passes through.")
    st = d["spacing_study"]
    if cid == "plan_min_cartesian":
        by = ", ".join(f"{sp:g} cm: {st['ranking'][i][0]}" for i, sp in enumerate(st["spacings_cm"]))
        ev.append(f"Smallest max Cartesian error by spacing (elbow-up): {by}. The paper gives no spacing, and the "
                  "ranking depends on it and on the IK branch.")
    if cid == "plan_degree":
        cart = st["max_cartesian_error_cm"]
        by = ", ".join(f"{sp:g} cm: {cart['quintic'][i] / cart['cubic'][i]:.2f}" for i, sp in enumerate(st["spacings_cm"]))
        ev.append(f"Quintic over cubic max Cartesian error by spacing (elbow-up): {by}. Both interpolate the same "
                  "waypoints with the same heuristic via velocities; the quintic's heuristic via accelerations "
                  "add curvature between them that the cubic does not have.")
    if cid == "plan_cartesian_values":
        c = d["table1_consistency"]
        imp, deg = c["implied_max_cartesian_error_cm"], c["implied_if_degrees_cm"]
        ev.append("Table 1 consistency: the paper's own mean joint errors (read as rad), put on the ideal UR5 path, "
                  f"move the tool by {fmt(min(imp.values()))}–{fmt(max(imp.values()))} cm, against its published "
                  f"{min(c['paper_max_cartesian_error_cm'].values()):g}–"
                  f"{max(c['paper_max_cartesian_error_cm'].values()):g} cm; read as degrees they would move it by "
                  f"{fmt(min(deg.values()), 2)}–{fmt(max(deg.values()), 2)} cm, still not the published numbers. Table 1 and "
                  "Fig. 5 cannot both describe one arm and path.")
    if cid in ("sens_w_init", "sens_c_init"):
        row = "w_init" if cid == "sens_w_init" else "c_init"
        cells = d["sensitivity"]["rows"].get(row, [])
        band = [c.get("metrics", {}).get("band") for c in cells]
        p95 = [c.get("metrics", {}).get("band_p95") for c in cells]
        e1 = [c.get("metrics", {}).get("e1_mean_3s") for c in cells]
        if cells and None not in band + p95 + e1:
            ev.append(f"Over the whole run from {SENSITIVITY_BAND_FROM_S:g} s the three settings' bands (max over "
                      "joints) are " + ", ".join(fmt(x, 2) for x in band) + " rad and their 95th percentiles "
                      + ", ".join(fmt(x, 2) for x in p95) + f" rad (largest over smallest {max(band) / min(band):.1f} "
                      f"and {max(p95) / min(p95):.1f}); the windows' mean |e1| ratio is {max(e1) / min(e1):.1f}.")
    if cid == "sens_gamma_w":
        cells = d["sensitivity"]["rows"].get("gamma_w", [])
        if len(cells) == 3:
            m1, m3 = cells[0].get("metrics", {}), cells[2].get("metrics", {})
            parts = []
            for thr in CONVERGENCE_THRESHOLDS_RAD:
                a, b = m1.get(f"convergence_time_s@{tag(thr)}"), m3.get(f"convergence_time_s@{tag(thr)}")
                parts.append(f"{tag(thr)} rad: {'never' if a is None else fmt(a) + ' s'} against "
                             f"{'never' if b is None else fmt(b) + ' s'}")
            ev.append("Convergence time of Γ_w setting 1 against setting 3, by threshold: " + "; ".join(parts)
                      + ". Which of the two converges first depends on the threshold; the paper names none.")
            sat = [c.get("metrics", {}).get("saturated_0_05s") for c in cells]
            if None not in sat and min(sat) > 0.05:
                ev.append("Share of control steps with a torque at its limit over the first 0.5 s, settings 1–3: "
                          + ", ".join(f"{100 * x:.0f} %" for x in sat) + ": the start offset is taken up at the "
                          "torque limit whatever Γ_w is.")
    if cid == "fric_afnnc_band":
        ev.append("The paper's “mainly fluctuates” fits a percentile better than a strict max: a single spike at a "
                  "joint-1 velocity reversal sets the max; the p95 alternative reads the band without it.")
    if cid == "fnn_response":
        ev.append(f"The response time counts until |F − F̂| is back within ±{_FR['error_band_nm']:g} N·m and stays "
                  "there 0.1 s; the paper defines neither this nor its Γ_w, network inputs or arm, all of which set "
                  "how fast Ŵ re-adapts after the payload jump.")
    return tuple(ev)


# ----------------------------------------------------------------------------- judge
def judge(d: dict) -> list[ClaimResult]:
    """Every claim of :data:`CLAIMS` decided on the assembled results ``d``."""
    out = []
    for c in CLAIMS:
        main = _decision(c, d, "tuned")
        shared = None
        if c.experiment in ("friction_step", "load_change"):
            shared = _decision(c, d, "shared")
            if main is None:
                main, shared = shared, None
        verdict = CANNOT_FAIL if c.cannot_fail and main.verdict != NOT_JUDGED else main.verdict
        alts = {a: [x if isinstance(x, str) else float(x) for x in _axis_values(a, d)] for a in c.alternatives}
        out.append(ClaimResult(c.id, c.section, c.words, c.kind, c.experiment, c.metrics, c.rule_text(), alts,
                               c.cannot_fail, verdict, main, shared, _evidence(c, main, d)))
    return out


def count(results) -> dict:
    """``{verdict: number}`` of the paper's claims (extensions are not counted) and ``n``."""
    paper = [r for r in results if _get(r, "kind") == PAPER]
    out = {v: sum(_get(r, "verdict") == v for r in paper) for v in VERDICTS}
    out["n"] = len(paper)
    return out


def _get(r, key):
    return r[key] if isinstance(r, dict) else getattr(r, key)


def as_dicts(results) -> list[dict]:
    """results.json's ``claims``: each :class:`ClaimResult` as a plain dict."""
    return [asdict(r) for r in results]
