"""The paper's control claims re-decided on other arms ("Beyond the paper: other arms").

Every claim of :data:`armtrack.experiments.claims.CLAIMS` of the friction step and the load
change (the FNN approximation included) has one entry in :data:`ARM_CLAIMS`:

* an **order** claim (who is below whom) keeps its rule, read on the arm's joints under the
  alternative axis ``joints``: on the max over joints, and on every joint (it must hold on
  each); it is decided over the draws by the same share rule and confidence as on planar2
  (:func:`armtrack.experiments.verdicts.share_interval`);
* a **magnitude** claim (a number of the paper, for its 2-DoF arm) is *not judged* on
  another arm, saying why.

Two of planar2's settings are magnitudes of its arm and get arm-sized alternatives here:
the recovery thresholds after the friction step (:data:`RECOVERY_THRESHOLDS_RAD`, one
decade above planar2's, as the arms' bands are) and the band of the approximation's
response time (:data:`APPROX_BANDS_NM`: the paper's ±2 N·m and two wider ones, the arms'
torques being larger). These verdicts are our extension, never in the paper's count.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, Callable

from armtrack.experiments import claims as C
from armtrack.experiments import verdicts as V
from armtrack.experiments import published
from armtrack.experiments.verdicts import Decision, View

__all__ = ["ARM_CLAIMS", "JOINT_READINGS", "RECOVERY_THRESHOLDS_RAD", "APPROX_BANDS_NM", "ArmClaim",
           "ArmClaimResult", "judge", "count"]

#: How an order claim is read on an arm with n joints (the axis ``joints``).
JOINT_READINGS = ("max over joints", "every joint")
#: Recovery thresholds after the friction step on the arms [rad] (planar2's × 10).
RECOVERY_THRESHOLDS_RAD = tuple(10.0 * t for t in C.RECOVERY_THRESHOLDS_RAD)
#: Bands of the approximation's response time on the arms [N·m]: the paper's, and wider.
APPROX_BANDS_NM = (published.fnn_response()["error_band_nm"], 5.0, 10.0)

#: The arms' alternative axes: name -> (what it varies, values, default).
AXES = {
    "joints": ("joints the order is read on", JOINT_READINGS, "max over joints"),
    "band_stat": C.AXES["band_stat"],
    "recovery_rad": ("recovery threshold after the friction step [rad]", RECOVERY_THRESHOLDS_RAD,
                     RECOVERY_THRESHOLDS_RAD[1]),
    "approx_window": C.AXES["approx_window"],
    "approx_band_nm": ("band |F − F̂| must be back within [N·m]", APPROX_BANDS_NM, APPROX_BANDS_NM[0]),
}

MAGNITUDE = ("a magnitude of the paper's 2-DoF arm: another arm's errors, torques and times have other scales, so "
             "only the order claims are judged on it")

FOUR = C.FOUR
_T3 = published.table3()


class ArmView(View):
    """A :class:`~armtrack.experiments.claims.View` on an arm of ``n_joints`` joints:
    :meth:`names` gives the stored names a metric is read under, by the ``joints`` reading
    (``"joint k"`` reads one joint, for the evidence)."""

    def __init__(self, values: dict, alt: dict, n_joints: int):
        super().__init__(values, alt)
        self.n_joints = n_joints

    def name(self, metric: str) -> str:
        head, dot, joint = metric.partition(".")
        if head in ("approx_response_5s", "approx_response_17s"):
            return f"{head}@{C.tag(self.alt.get('approx_band_nm', APPROX_BANDS_NM[0]))}{dot}{joint}"
        return super().name(metric)

    def names(self, metric: str) -> list[str]:
        reading = self.alt.get("joints", JOINT_READINGS[0])
        if reading == "every joint":
            return [f"{metric}.j{k}" for k in range(1, self.n_joints + 1)]
        if reading.startswith("joint "):
            return [f"{metric}.j{reading.split()[1]}"]
        return [metric]


def _smallest(v: ArmView, metric: str, who: str = "afnnc", among=FOUR) -> bool | None:
    if any(v.values.get(c) is None for c in among):
        return None
    return C._all(*(C._smallest({c: v.m(c, m) for c in among}, who) for m in v.names(metric)))


def _below(v: ArmView, metric: str, a: str, others) -> bool | None:
    if any(v.values.get(c) is None for c in (a, *others)):
        return None
    return all(C.lt(v.m(a, m), v.m(b, m)) for m in v.names(metric) for b in others)


def _in_order(v: ArmView, metric: str, want) -> bool | None:
    if any(v.values.get(c) is None for c in want):
        return None
    return all(C.lt(v.m(a, m), v.m(b, m)) for m in v.names(metric) for a, b in zip(want, want[1:]))


@dataclass(frozen=True, kw_only=True)
class ArmClaim:
    """A planar2 claim as it is decided on another arm.

    Attributes
    ----------
    id : the claim of :data:`armtrack.experiments.claims.CLAIMS` it re-decides
    rule : ``ArmView -> bool | None`` (None: a number it needs is missing); None when the
        claim is not judged on other arms (``not_judged`` says why)
    rule_text : the rule in words
    metrics : the metrics the rule reads, the first one shown per joint in the evidence
    alternatives : axes of :data:`AXES`
    shown : ``{label: (controller, metric)}``, the numbers beside the verdict (max over joints)
    """

    id: str
    rule: Callable | None = field(default=None, repr=False)
    rule_text: str = ""
    metrics: tuple = ()
    alternatives: tuple = ()
    shown: dict = field(default_factory=dict)
    not_judged: str = ""
    paper: dict = field(default_factory=dict)

    def numbers(self, v: ArmView) -> dict:
        return {label: v.m(c, m) for label, (c, m) in self.shown.items()}


def _shown(metric: str, label: str, who=FOUR) -> dict:
    return {f"{published.paper_name(c)} {label}": (c, metric) for c in who}


_COLS = (("jump_5s", 0, "jump error at the first load jump [rad]"),
         ("jump_17s", 1, "jump error at the second load jump [rad]"),
         ("steady_state", 2, "steady-state error [rad]"))
_J = ("joints",)


def _arm_claims() -> tuple[ArmClaim, ...]:
    others = [c for c in FOUR if c != "afnnc"]
    resp = ("approx_response_5s", "approx_response_17s")
    out = [
        ArmClaim(id="fric_afnnc_smallest", metrics=("band",), alternatives=_J + ("band_stat",),
                 rule=lambda v: _smallest(v, "band"),
                 rule_text="AFNNC's band after the step is below RBF's, NTS's and MAC's.",
                 shown=_shown("band", "band [rad]")),
        ArmClaim(id="fric_afnnc_band", not_judged=MAGNITUDE),
        ArmClaim(id="fric_order", metrics=("band",), alternatives=_J + ("band_stat",),
                 rule=lambda v: _below(v, "band", "rbf", ("ntsm", "smc")),
                 rule_text="RBF's band is below NTS's and MAC's (what the paper says of both joints; its joint-2 "
                           "order of NTS and MAC is planar2's).",
                 shown=_shown("band", "band [rad]", others)),
        ArmClaim(id="fric_afnnc_faster_than_rbf", metrics=("recovery_s",), alternatives=_J + ("recovery_rad",),
                 rule=lambda v: _below(v, "recovery_s", "afnnc", ("rbf",)),
                 rule_text=f"AFNNC's recovery after the step (until |e| stays below the threshold for the rest of "
                           f"[step, step + {C.RECOVERY_WINDOW_S:g} s]; not recovered = ∞) is shorter than RBF's.",
                 shown=_shown("recovery_s", "recovery [s after the step]", ("afnnc", "rbf"))),
        ArmClaim(id="load_table3", metrics=tuple(k for k, _, _ in _COLS), alternatives=_J,
                 rule=lambda v: C._all(*(_smallest(v, k) for k, _, _ in _COLS)),
                 rule_text="In each Table 3 column (both jump errors and the steady-state error) AFNNC is below "
                           "RBF, NTS and MAC.",
                 shown={k: v for col, _, lab in _COLS for k, v in _shown(col, lab).items()}),
        ArmClaim(id="load_afnnc_values", not_judged=MAGNITUDE),
        ArmClaim(id="fnn_response", not_judged=MAGNITUDE),
        ArmClaim(id="fnn_faster_than_rbf", metrics=resp, alternatives=_J + ("approx_band_nm",),
                 rule=lambda v: C._all(*(_below(v, k, "afnnc", ("rbf",)) for k in resp)),
                 rule_text="After each load jump AFNNC's response time (until |F − F̂| is back within the band for "
                           "0.1 s) is shorter than RBF's.",
                 shown={**_shown(resp[0], "response after jump 1 [s]", ("afnnc", "rbf")),
                        **_shown(resp[1], "response after jump 2 [s]", ("afnnc", "rbf"))}),
        ArmClaim(id="fnn_fits_better", metrics=("approx_error",), alternatives=_J + ("approx_window",),
                 rule=lambda v: _below(v, "approx_error", "afnnc", ("rbf",)),
                 rule_text="AFNNC's max |F − F̂| is below RBF's.",
                 shown=_shown("approx_error", "max |F − F̂| [N·m]", ("afnnc", "rbf"))),
        ArmClaim(id="fnn_error_range", not_judged=MAGNITUDE),
    ]
    for k, i, lab in _COLS:
        want = tuple(sorted(FOUR, key=lambda c: _T3[c][i]))
        out.append(ArmClaim(id=f"ext_table3_order_{k}", metrics=(k,), alternatives=_J,
                            rule=lambda v, k=k, want=want: _in_order(v, k, want),
                            rule_text=f"Sorting our {lab.split(' [')[0]} gives "
                                      + " < ".join(published.paper_name(c) for c in want) + ".",
                            shown=_shown(k, lab)))
    return tuple(out)


#: Every friction-step and load-change claim, as decided on another arm.
ARM_CLAIMS = _arm_claims()


@dataclass(frozen=True, kw_only=True)
class ArmClaimResult:
    """One claim on one arm: ``verdict`` (:data:`armtrack.experiments.claims.VERDICTS`),
    ``decision`` (None when not judged; ``not_judged`` says why), the claim's verdict on
    planar2 for comparison, and ``evidence`` from the runs (per joint) where it is not
    confirmed or differs from planar2's."""

    id: str
    section: str
    kind: str
    experiment: str
    rule: str
    alternatives: dict[str, list[Any]]
    verdict: str
    decision: Decision | None
    not_judged: str
    planar2_verdict: str | None
    evidence: tuple[str, ...]


def _alternatives(claim: ArmClaim) -> list[dict]:
    import itertools

    axes = [(a, AXES[a][1]) for a in claim.alternatives]
    return [dict(zip([a for a, _ in axes], combo)) for combo in itertools.product(*[v for _, v in axes])]


def _label(alt: dict) -> str:
    rest = {k: v for k, v in alt.items() if k not in ("joints", "approx_band_nm")}
    parts = [alt["joints"]] if "joints" in alt else []
    if "approx_band_nm" in alt:
        parts.append(f"band ±{alt['approx_band_nm']:g} N·m")
    if rest:
        parts.append(V.alt_label(rest))
    return ", ".join(parts)


def _decide(claim: ArmClaim, views: list[dict], n_joints: int, basis: str) -> Decision:
    outcomes = []
    for alt in _alternatives(claim):
        o = V.outcome(alt, [claim.rule(ArmView(v, alt, n_joints)) for v in views], True)
        outcomes.append(dataclasses.replace(o, label=_label(alt)))
    verdict, flips = V.decide(outcomes)
    default = {a: AXES[a][2] for a in claim.alternatives}
    numbers = V.numbers(claim, views, default, view=lambda v, a: ArmView(v, a, n_joints))
    return Decision(verdict=verdict, outcomes=tuple(outcomes), flips=flips, basis=basis, numbers=numbers,
                    numbers_under=_label(default))


def _evidence(claim: ArmClaim, views: list[dict], n_joints: int) -> tuple[str, ...]:
    """Per joint: in how many draws the rule holds there, and the medians of its first
    metric, so a reader sees which joint and which controller decide it."""
    default = {a: AXES[a][2] for a in claim.alternatives if a != "joints"}
    parts, med = [], []
    metric = claim.metrics[0]
    who = list(dict.fromkeys(c for c, _ in claim.shown.values()))
    for k in range(1, n_joints + 1):
        alt = {**default, "joints": f"joint {k}"}
        got = [claim.rule(ArmView(v, alt, n_joints)) for v in views]
        known = [g for g in got if g is not None]
        parts.append(f"j{k} {sum(map(bool, known))}/{len(known)}")
        v0 = ArmView({}, alt, n_joints)
        name = v0.name(v0.names(metric)[0])
        # a time never reached (None) counts as +inf, as the rules count it
        vals = {c: [math.inf if x[c].get(name) is None else x[c][name] for x in views if x.get(c) is not None]
                for c in who}
        med.append(f"j{k} " + ", ".join(f"{published.paper_name(c)} {_med(xs)}" for c, xs in vals.items()))
    return (f"Holds per joint ({V.alt_label(default) if default else 'the rule as stated'}), draws where it holds: "
            + ", ".join(parts) + ".",
            f"Medians over draws of {metric} by joint: " + "; ".join(med) + ".")


def _med(xs: list) -> str:
    import statistics

    if not xs:
        return "no run"
    m = statistics.median(xs)
    return "never" if math.isinf(m) else C.fmt(m)


def judge(exps: dict, n_joints: int, n: int, planar2: dict) -> list[ArmClaimResult]:
    """Every claim of :data:`ARM_CLAIMS` on one arm: ``exps`` = ``{experiment:
    ArmExperiment}``, ``n`` draws per controller, ``planar2`` = ``{claim id: verdict}``."""
    by_id = {c.id: c for c in C.CLAIMS}
    out = []
    for claim in ARM_CLAIMS:
        base = by_id[claim.id]
        alts = {a: [x if isinstance(x, str) else float(x) for x in AXES[a][1]] for a in claim.alternatives}
        common = dict(id=claim.id, section=base.section, kind=base.kind, experiment=base.experiment,
                      alternatives=alts, planar2_verdict=planar2.get(claim.id))
        if claim.rule is None:
            out.append(ArmClaimResult(**common, rule=base.rule_text(), verdict=C.NOT_JUDGED, decision=None,
                                      not_judged=claim.not_judged, evidence=()))
            continue
        views = V.draw_views(exps[base.experiment].draws, n)
        untuned = [c for c in exps[base.experiment].untuned if c in {w for w, _ in claim.shown.values()} | {"afnnc"}]
        why = exps[base.experiment].untuned
        basis = f"{n} draws at tuned gains" + (
            " (" + "; ".join(f"{published.paper_name(c)} at the scenario's own gains: {why[c]}" for c in untuned) + ")"
            if untuned else "")
        dec = _decide(claim, views, n_joints, basis)
        differs = dec.verdict != planar2.get(claim.id)
        ev = _evidence(claim, views, n_joints) if (dec.verdict != C.CONFIRMED or differs) else ()
        out.append(ArmClaimResult(**common, rule=claim.rule_text, verdict=dec.verdict, decision=dec, not_judged="",
                                  evidence=ev))
    return out


def count(arms: dict) -> dict:
    """``{arm: {verdict: number, "n": claims}}`` of the paper's claims on each arm
    (extensions not counted)."""
    return {arm: V.count(a.claims) for arm, a in arms.items()}
