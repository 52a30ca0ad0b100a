"""How a claim is decided: each claim of :data:`armtrack.experiments.claims.CLAIMS`
re-decided under every combination of its alternatives and, for the friction-step and
load-change claims, over the seeded draws at tuned gains, where each share carries its
exact (Clopper–Pearson) :data:`~armtrack.experiments.claims.CONFIDENCE_LEVEL` interval:
*confirmed* if the interval's lower end is at least ``SHARE_CONFIRMED`` under every
alternative, *not confirmed* if its upper end is at most ``SHARE_REJECTED`` under every
alternative, otherwise *inconclusive*, naming where it flips (:func:`decision_rule_text`).
A planning or sensitivity claim (one deterministic run per alternative) is decided over its
alternatives alone: confirmed if it holds under every one, not confirmed if under none. The
same claims at the shared gains (one run each) are decided beside, not counted.

:func:`judge` takes the typed results (:mod:`armtrack.experiments.results`) and returns
one :class:`ClaimResult` per claim, with the evidence our runs give where one is not
confirmed.
"""

from __future__ import annotations

import functools
import itertools
import math
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any, Callable

import numpy as np

from armtrack.experiments import published
from armtrack.experiments.claims import (
    APPROX_WINDOWS, AXES, BAND_STATS, BOUND_READINGS, within_bound, CANNOT_FAIL, CLAIMS, CONFIDENCE_LEVEL, CONFIRMED, CONVERGENCE_THRESHOLDS_RAD, DRAWN, FAILS,
    FRICTION_BAND_FROM_S, HOLDS, INCONCLUSIVE, MIN_DRAWS, NOT_CONFIRMED, NOT_JUDGED, ORDER_TOLERANCE_REL, PAPER,
    PLANNERS, RECOVERY_THRESHOLDS_RAD, RECOVERY_WINDOW_S, SENSITIVITY_BAND_FROM_S, SHARE_CONFIRMED,
    SHARE_REJECTED, UNDECIDED, VERDICTS, Claim, fmt, tag)
from armtrack.sim.result import RunStatus

if TYPE_CHECKING:  # the typed results import ClaimResult from here
    from armtrack.experiments.results import Results

__all__ = ["View", "alt_label", "axis_values", "Outcome", "Number", "Decision", "ClaimResult", "share_interval", "median_interval",
           "decision_rule_text", "draws_power_text", "draw_views", "outcome", "decide", "numbers", "judge", "count", "as_dicts"]

_FR = published.fnn_response()


def _fmt_g(x: float) -> str:
    return f"{x:g}"


@functools.lru_cache(maxsize=None)
def share_interval(k: int, n: int) -> tuple[float, float]:
    """The exact binomial (Clopper–Pearson) :data:`CONFIDENCE_LEVEL` interval of a share
    ``k`` of ``n`` (scipy's ``binomtest(...).proportion_ci(method="exact")``)."""
    from scipy.stats import binomtest

    ci = binomtest(int(k), int(n)).proportion_ci(confidence_level=CONFIDENCE_LEVEL, method="exact")
    return float(ci.low), float(ci.high)


@functools.lru_cache(maxsize=None)
def _median_ranks(n: int) -> tuple[int, int] | None:
    """0-based order statistics that bracket the median of ``n`` values at
    :data:`CONFIDENCE_LEVEL` (scipy's ``quantile_test`` on the ranks themselves)."""
    from scipy.stats import quantile_test

    ci = quantile_test(np.arange(n, dtype=float), q=(n - 1) / 2, p=0.5).confidence_interval(CONFIDENCE_LEVEL)
    if not (math.isfinite(ci.low) and math.isfinite(ci.high)):
        return None
    return int(ci.low), int(ci.high)


def median_interval(values) -> tuple[float | None, float | None]:
    """A distribution-free :data:`CONFIDENCE_LEVEL` interval of the median (order
    statistics, scipy's ``quantile_test``); ``(None, None)`` where too few values allow one."""
    x = np.sort(np.asarray(values, dtype=float))
    ranks = _median_ranks(int(x.size)) if x.size >= 2 else None
    if ranks is None:
        return None, None
    return float(x[ranks[0]]), float(x[ranks[1]])


def decision_rule_text() -> str:
    """The verdict rule in words, from its constants (the page and docs/method.md say this)."""
    pct = f"{100 * CONFIDENCE_LEVEL:g} %"
    return (f"Over draws, each share comes with its exact binomial (Clopper–Pearson) {pct} interval. A claim is "
            f"confirmed when the interval's lower end is at least {SHARE_CONFIRMED:g} under every alternative, not "
            f"confirmed when its upper end is at most {SHARE_REJECTED:g} under every alternative, and otherwise "
            f"inconclusive, naming where it flips; at least {MIN_DRAWS} draws are run ({MIN_DRAWS} of {MIN_DRAWS} "
            f"give a lower end of {share_interval(MIN_DRAWS, MIN_DRAWS)[0]:.3f}). A claim without draws (one "
            "deterministic run per alternative) is confirmed when it holds under every alternative, not confirmed "
            "when under none, otherwise inconclusive.")


def draws_power_text(n: int) -> str:
    """One sentence on what ``n`` draws can and cannot show, computed with scipy."""
    from scipy.stats import binom

    ok = [k for k in range(n + 1) if share_interval(k, n)[0] >= SHARE_CONFIRMED]
    kmin = ok[0] if ok else None
    p90 = float(binom.sf(kmin - 1, n, 0.9)) if kmin is not None else 0.0
    p99 = float(binom.sf(kmin - 1, n, 0.99)) if kmin is not None else 0.0
    lo = share_interval(n, n)[0]
    if kmin is None:
        return (f"With {n} draws no claim can be confirmed: even {n} of {n} give a lower end of {lo:.3f}, below "
                f"{SHARE_CONFIRMED:g}.")
    return (f"With {n} draws a confirmed claim held in at least {kmin} of them, so it holds for at least "
            f"{100 * SHARE_CONFIRMED:g} % of such plants at {100 * CONFIDENCE_LEVEL:g} % confidence; but a claim "
            f"true for 90 % of plants is confirmed only with probability {p90:.2f} (99 %: {p99:.2f}), so "
            "inconclusive says the draws are too few to tell, not that the claim is false.")



# ----------------------------------------------------------------------------- views
def axis_values(axis: str, d: Results) -> tuple:
    if axis == "spacing_cm":
        return tuple(d.spacing_study.spacings_cm)
    return AXES[axis][1]


def alt_label(alt: dict) -> str:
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
        elif k == "bound_reading":
            parts.append("bounds strict" if v == "strict" else f"bounds with {BOUND_READINGS[v]:g}× slack")
        elif k == "sens_stat":
            parts.append(f"settings compared by {v}")
        elif k == "approx_window":
            parts.append(f"|F − F̂| {v}")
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
        elif head == "approx_error":
            head = APPROX_WINDOWS[self.alt.get("approx_window", "from 1 s")]
        return head + dot + joint

    def bound(self, ours, bound) -> bool | None:
        """``ours`` within a bound the paper states, as the alternative reads bounds."""
        return within_bound(ours, bound, BOUND_READINGS[self.alt.get("bound_reading", "2× the bound")])

    def m(self, who, metric: str):
        v = self.values.get(who)
        if v is None:
            return None
        return v.get(self.name(metric))


# ----------------------------------------------------------------------------- results
@dataclass(frozen=True, kw_only=True)
class Outcome:
    """The claim under one alternative: it holds in ``k`` of ``n`` draws (1 or 0 of 1 for a
    single run), ``share`` = k/n (None: not computed), with the share's exact
    :data:`CONFIDENCE_LEVEL` interval [``low``, ``high``] over draws (None for one run), and
    ``reading``: :data:`HOLDS`, :data:`FAILS` or :data:`UNDECIDED` (None: not computed)."""

    alternative: dict[str, Any]
    label: str
    share: float | None
    n: int
    k: int | None = None
    low: float | None = None
    high: float | None = None
    reading: str | None = None


@dataclass(frozen=True, kw_only=True)
class Number:
    """One number beside the paper's: ``ours`` (a single run) or the median over the ``n``
    draws where it was computed, with the 2.5–97.5 % range over draws (``low``, ``high``)
    and the median's distribution-free :data:`CONFIDENCE_LEVEL` interval
    (``median_low``, ``median_high``; None where n is too small for one)."""

    label: str
    paper: float | None
    ours: float | None
    low: float | None = None
    high: float | None = None
    median_low: float | None = None
    median_high: float | None = None
    n: int = 1


@dataclass(frozen=True, kw_only=True)
class Decision:
    """A verdict and how it was reached: every alternative's outcome, and the flip."""

    verdict: str
    outcomes: tuple[Outcome, ...]
    flips: str
    basis: str  # "36 draws at tuned gains", "one run at the shared gains", "its alternatives"
    numbers: tuple[Number, ...]
    numbers_under: str  # the alternative the numbers are shown under


@dataclass(frozen=True, kw_only=True)
class ClaimResult:
    id: str
    section: str
    words: str
    reading: str
    kind: str
    experiment: str
    metrics: tuple[str, ...]
    rule: str
    alternatives: dict[str, list[Any]]
    cannot_fail: str
    verdict: str
    decision: Decision
    shared: Decision | None
    evidence: tuple[str, ...]


def outcome(alt: dict, results: list, over_draws: bool) -> Outcome:
    """One alternative's outcome from the rule's results (one per draw or run)."""
    known = [r for r in results if r is not None]
    n, k = len(known), sum(bool(r) for r in known)
    label = alt_label(alt)
    if not known:
        return Outcome(alternative=alt, label=label, share=None, n=0)
    if not over_draws:
        return Outcome(alternative=alt, label=label, share=k / n, n=n, k=k,
                       reading=HOLDS if k == n else FAILS if k == 0 else UNDECIDED)
    lo, hi = share_interval(k, n)
    reading = HOLDS if lo >= SHARE_CONFIRMED else FAILS if hi <= SHARE_REJECTED else UNDECIDED
    return Outcome(alternative=alt, label=label, share=k / n, n=n, k=k, low=lo, high=hi, reading=reading)


def outcome_text(o: Outcome) -> str:
    if o.low is None:
        return o.label
    return f"{o.label} ({o.k} of {o.n} draws, {100 * CONFIDENCE_LEVEL:g} % interval [{o.low:.2f}, {o.high:.2f}])"


def decide(outcomes: list[Outcome]) -> tuple[str, str]:
    known = [o for o in outcomes if o.reading is not None]
    if not known:
        return NOT_JUDGED, "a run it needs failed or a number is missing"
    missing = [o.label for o in outcomes if o.reading is None]
    if all(o.reading == HOLDS for o in known):
        v = CONFIRMED
    elif all(o.reading == FAILS for o in known):
        v = NOT_CONFIRMED
    else:
        v = INCONCLUSIVE
    flips = ""
    if v == INCONCLUSIVE:
        parts = []
        for reading, head in ((HOLDS, "holds under "), (FAILS, "fails under "),
                              (UNDECIDED, "undecided over the draws under ")):
            these = [outcome_text(o) for o in known if o.reading == reading]
            if these:
                parts.append(head + "; ".join(these))
        flips = ", ".join(parts)
    if missing:
        flips = (flips + "; " if flips else "") + "not computed under " + "; ".join(missing)
    return v, flips


def _alternatives(claim: Claim, d: Results) -> list[dict]:
    axes = [(a, axis_values(a, d)) for a in claim.alternatives]
    return [dict(zip([a for a, _ in axes], combo)) for combo in itertools.product(*[v for _, v in axes])]


def _default_alt(claim: Claim, d: Results) -> dict:
    out = {}
    for a in claim.alternatives:
        vals = axis_values(a, d)
        out[a] = AXES[a][2] if AXES[a][2] in vals else vals[0]
    return out


def _ok(rec) -> bool:
    return rec.status in (RunStatus.OK, RunStatus.LIMITS_EXCEEDED)


def draw_views(runs: dict, n: int) -> list[dict]:
    """``{controller: metrics}`` of each of ``n`` draws from ``runs`` (controller → its
    draws' records), None for a draw missing or ending otherwise than ok or over a limit."""
    return [{c: (rs[i].metrics if i < len(rs) and _ok(rs[i]) else None) for c, rs in runs.items()}
            for i in range(n)]


def _experiment_views(claim: Claim, d: Results, alt: dict, variant: str) -> list[dict] | None:
    """The values one rule reads under ``alt``: a list (one per draw; one for a single run).
    ``variant`` "tuned" reads the draws, "shared" the single run beside them (the shared
    gains; for the sensitivity, the nominal plant)."""
    exp = claim.experiment
    if exp == "rectangle":
        r = d.rectangle_branches.get(alt["ik_branch"], {}).get(_fmt_g(alt["spacing_cm"]))
        return [r] if r is not None else [{}]
    n = d.draws.n
    if exp == "sensitivity":
        if variant == "shared":
            return [{row: [c.metrics if _ok(c) else {} for c in cells]
                     for row, cells in d.sensitivity.rows.items()}]
        rows = d.draws.sensitivity.rows
        if not rows:
            return None
        return [{row: [(ds[i].metrics if i < len(ds) and _ok(ds[i]) else {}) for ds in cells]
                 for row, cells in rows.items()} for i in range(n)]
    if variant == "shared":
        return [{c: (r.metrics if _ok(r) else None) for c, r in getattr(d, exp).runs.items()}]
    runs = getattr(d.draws, exp).runs
    return draw_views(runs, n) if runs else None


def numbers(claim: Claim, views: list[dict], alt: dict, view: Callable = View) -> tuple:
    per = [claim.numbers(view(v, alt)) for v in views]
    if not per:
        return ()
    out = []
    for label in per[0]:
        raw = [p.get(label) for p in per]
        paper = claim.paper.get(label)
        if len(per) == 1:
            out.append(Number(label=label, paper=paper, ours=raw[0]))
            continue
        vals = [x for x in raw if x is not None and math.isfinite(x)]
        if vals:
            lo, med, hi = np.percentile(vals, [2.5, 50.0, 97.5])
            mlo, mhi = median_interval(vals)
            out.append(Number(label=label, paper=paper, ours=float(med), low=float(lo), high=float(hi),
                              median_low=mlo, median_high=mhi, n=len(vals)))
        else:
            out.append(Number(label=label, paper=paper, ours=None, n=0))
    return tuple(out)


def _decision(claim: Claim, d: Results, variant: str, cache: dict) -> Decision | None:
    over_draws = claim.experiment in DRAWN and variant == "tuned"

    def views_of(alt):
        if claim.experiment == "rectangle":  # the only views that depend on the alternative
            return _experiment_views(claim, d, alt, variant)
        key = (claim.experiment, variant)
        if key not in cache:
            cache[key] = _experiment_views(claim, d, alt, variant)
        return cache[key]

    outcomes = []
    for alt in _alternatives(claim, d):
        views = views_of(alt)
        if views is None:
            return None
        outcomes.append(outcome(alt, [claim.rule(View(v, alt)) for v in views], over_draws))
    verdict, flips = decide(outcomes)
    alt = _default_alt(claim, d)
    views = views_of(alt) or [{}]
    if not over_draws:
        basis = {"rectangle": "its alternatives", "sensitivity": "one run on the nominal plant"}.get(
            claim.experiment, "one run at the shared gains")
    elif claim.experiment == "sensitivity":
        basis = f"{d.draws.n} draws of the plant at Table 2's settings"
    else:
        basis = f"{d.draws.n} draws at {'placeholder' if d.tuned.placeholder else 'tuned'} gains"
    return Decision(verdict=verdict, outcomes=tuple(outcomes), flips=flips, basis=basis,
                    numbers=numbers(claim, views, alt), numbers_under=alt_label(alt))


# ----------------------------------------------------------------------------- evidence
def _evidence(claim: Claim, res: Decision, d: Results) -> tuple:
    """What our runs say about a claim that is not confirmed, once, for this claim."""
    if res.verdict == CONFIRMED:
        return ()
    ev = []
    cid = claim.id
    if cid == "plan_joint1_change":
        ch = {m: d.rectangle.methods[m].joint1_displacement_change_rad for m in PLANNERS}
        if max(ch.values()) - min(ch.values()) <= ORDER_TOLERANCE_REL * max(ch.values()):
            ev.append(f"All three planners give the same change ({fmt(ch['cubic'], 4)} rad): over the first second "
                      "joint 1 reaches its extremes at waypoints, which every planner passes through.")
    st = d.spacing_study
    if cid == "plan_min_cartesian":
        by = ", ".join(f"{sp:g} cm: {st.ranking[i][0]}" for i, sp in enumerate(st.spacings_cm))
        ev.append(f"Smallest max Cartesian error by spacing (elbow-up): {by}. The paper gives no spacing, and the "
                  "ranking depends on it and on the IK branch.")
    if cid == "plan_degree":
        cart = st.max_cartesian_error_cm
        by = ", ".join(f"{sp:g} cm: {cart['quintic'][i] / cart['cubic'][i]:.2f}" for i, sp in enumerate(st.spacings_cm))
        ev.append(f"Quintic over cubic max Cartesian error by spacing (elbow-up): {by}. Both interpolate the same "
                  "waypoints with the same heuristic via velocities; the quintic's heuristic via accelerations "
                  "add curvature between them that the cubic does not have.")
    if cid == "plan_cartesian_values":
        c = d.table1_consistency
        imp, deg = c.implied_max_cartesian_error_cm, c.implied_if_degrees_cm
        ev.append("Table 1 consistency: the paper's own mean joint errors (read as rad), put on the ideal UR5 path, "
                  f"move the tool by {fmt(min(imp.values()))}–{fmt(max(imp.values()))} cm, against its published "
                  f"{min(c.paper_max_cartesian_error_cm.values()):g}–"
                  f"{max(c.paper_max_cartesian_error_cm.values()):g} cm; read as degrees they would move it by "
                  f"{fmt(min(deg.values()), 2)}–{fmt(max(deg.values()), 2)} cm, still not the published numbers. Table 1 and "
                  "Fig. 5 cannot both describe one arm and path.")
    if cid == "sens_c_init":
        ev.append(f"Table 2's base Ŵ(0) is uniform (all {published.table2()['w_init'][1]!r}: 10): the normalised "
                  "firing strengths sum to 1, so F̂(0) = 10 for every c(0) and κ(0); the three settings start from "
                  "the same estimate and differ only through the adaptation that follows.")
    if cid in ("sens_w_init", "sens_c_init"):
        row = "w_init" if cid == "sens_w_init" else "c_init"
        cells = d.sensitivity.rows.get(row, [])
        band = [c.metrics.get("band") for c in cells]
        p95 = [c.metrics.get("band_p95") for c in cells]
        e1 = [c.metrics.get("e1_mean_3s") for c in cells]
        if cells and None not in band + p95 + e1:
            ev.append(f"Over the whole run from {SENSITIVITY_BAND_FROM_S:g} s the three settings' bands (max over "
                      "joints) are " + ", ".join(fmt(x, 2) for x in band) + " rad and their 95th percentiles "
                      + ", ".join(fmt(x, 2) for x in p95) + f" rad (largest over smallest {max(band) / min(band):.1f} "
                      f"and {max(p95) / min(p95):.1f}); the windows' mean |e1| ratio is {max(e1) / min(e1):.1f}.")
    if cid == "sens_gamma_w":
        cells = d.sensitivity.rows.get("gamma_w", [])
        if len(cells) == 3:
            m1, m3 = cells[0].metrics, cells[2].metrics
            parts = []
            for thr in CONVERGENCE_THRESHOLDS_RAD:
                a, b = m1.get(f"convergence_time_s@{tag(thr)}"), m3.get(f"convergence_time_s@{tag(thr)}")
                parts.append(f"{tag(thr)} rad: {'never' if a is None else fmt(a) + ' s'} against "
                             f"{'never' if b is None else fmt(b) + ' s'}")
            ev.append("Convergence time of Γ_w setting 1 against setting 3, by threshold: " + "; ".join(parts)
                      + ". Which of the two converges first depends on the threshold; the paper names none.")
            sat = [c.metrics.get("saturated_0_05s") for c in cells]
            if None not in sat and min(sat) > 0.05:
                ev.append("Share of control steps with a torque at its limit over the first 0.5 s, settings 1–3: "
                          + ", ".join(f"{100 * x:.0f} %" for x in sat) + ": the start offset is taken up at the "
                          "torque limit whatever Γ_w is.")
    if cid == "fric_afnnc_band":
        peaks = (d.friction_step.band_peaks or {}).get("afnnc")
        if peaks:
            rev = peaks.reversals_s
            rev_txt = (f"the reference's joint velocities reverse at {', '.join(f'{t:.2f}' for t in rev)} s"
                       if rev else "no joint velocity of the reference reverses in the window")
            where = "; ".join(f"joint {j + 1}: {fmt(m)} rad at {t:.2f} s" for j, (m, t) in
                              enumerate(zip(peaks.max_rad, peaks.at_s)))
            ev.append(f"At the shared gains AFNNC's largest |e| after {FRICTION_BAND_FROM_S:g} s is {where}; "
                      f"{rev_txt}; |e| rises above half the band in {peaks.excursions} separate excursion(s). The "
                      "p95 alternative reads the band without its largest samples.")
    if cid == "fric_afnnc_faster_than_rbf":
        runs = d.draws.friction_step.runs
        parts = []
        for c in ("afnnc", "rbf"):
            rs = [r for r in runs.get(c, []) if _ok(r)]
            if rs:
                never = {thr: sum(r.metrics.get(f"recovery_s@{tag(thr)}.j1") is None for r in rs)
                         for thr in RECOVERY_THRESHOLDS_RAD}
                parts.append(f"{published.paper_name(c)} not recovered within {RECOVERY_WINDOW_S:g} s in "
                             + ", ".join(f"{never[t]} of {len(rs)} draws at {tag(t)} rad" for t in never))
        if parts:
            ev.append("; ".join(parts) + ".")
    if cid == "fnn_response":
        ev.append(f"The response time counts until |F − F̂| is back within ±{_FR['error_band_nm']:g} N·m and stays "
                  "there 0.1 s; the paper defines neither this nor its Γ_w, network inputs or arm, all of which set "
                  "how fast Ŵ re-adapts after the payload jump.")
    return tuple(ev)


# ----------------------------------------------------------------------------- judge
def judge(d: Results) -> list[ClaimResult]:
    """Every claim of :data:`CLAIMS` decided on the typed results ``d`` (its ``claims``
    and ``count`` are not read; :func:`armtrack.experiments.results.load` reads a
    ``results.json`` into them)."""
    out, cache = [], {}
    for c in CLAIMS:
        main = _decision(c, d, "tuned", cache)
        shared = None
        if c.experiment in DRAWN:
            shared = _decision(c, d, "shared", cache)
            if main is None:
                main, shared = shared, None
        verdict = CANNOT_FAIL if c.cannot_fail and main.verdict != NOT_JUDGED else main.verdict
        alts = {a: [x if isinstance(x, str) else float(x) for x in axis_values(a, d)] for a in c.alternatives}
        out.append(ClaimResult(id=c.id, section=c.section, words=c.words, reading=c.reading, kind=c.kind,
                               experiment=c.experiment, metrics=c.metrics, rule=c.rule_text(), alternatives=alts,
                               cannot_fail=c.cannot_fail, verdict=verdict, decision=main, shared=shared,
                               evidence=_evidence(c, main, d)))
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
