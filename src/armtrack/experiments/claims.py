"""The paper's claims, each judged by a rule computed from our numbers (docs/method.md §7).

:func:`judge` takes the assembled results of :mod:`armtrack.experiments.reproduce` and
returns one record per claim: the claim in the paper's words, the rule in ours, the
verdict (``confirmed`` / ``not confirmed``, or ``not judged`` when a run it needs
failed), the numbers that decided it and — for a claim not confirmed — the evidence our
runs give about why. No verdict is written down anywhere: each is computed here.

"At the paper's magnitude" means within a factor 2 of the paper's figure (both ways);
"at or below" means at most twice the paper's figure.
"""

from __future__ import annotations

import math

from armtrack.experiments import published

__all__ = ["judge", "MAGNITUDE_FACTOR", "CONFIRMED", "NOT_CONFIRMED", "NOT_JUDGED"]

#: "At the paper's magnitude": within this factor of the paper's figure.
MAGNITUDE_FACTOR = 2.0
#: An acceleration jump above this [rad/s²] at a via point makes a planner's jerk unbounded.
ACC_JUMP_TOL = 1e-3
CONFIRMED, NOT_CONFIRMED, NOT_JUDGED = "confirmed", "not confirmed", "not judged"
PLANNERS = published.PLANNERS
FOUR = published.PAPER_CONTROLLERS


def _verdict(ok) -> str:
    if ok is None:
        return NOT_JUDGED
    return CONFIRMED if ok else NOT_CONFIRMED


def _fmt(x, digits=3) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "n/a"
    return f"{x:.{digits}g}"


def _name(c: str) -> str:
    return published.paper_name(c)


def _order_text(names, values) -> str:
    return " < ".join(f"{_name(n)} {_fmt(values[n])}" for n in names)


def _at_magnitude(ours, paper) -> bool:
    return paper / MAGNITUDE_FACTOR <= ours <= paper * MAGNITUDE_FACTOR


def _claim(cid, section, claim, rule, ok, numbers, variant="", evidence=None) -> dict:
    return {"id": cid, "section": section, "claim": claim, "rule": rule, "verdict": _verdict(ok),
            "numbers": numbers, "variant": variant, "evidence": evidence or []}


# ----------------------------------------------------------------------------- evidence
def _spacing_evidence(d) -> str:
    st = d["spacing_study"]
    smallest = ", ".join(f"{sp:g} cm {st['ranking'][i][0]}" for i, sp in enumerate(st["spacings_cm"]))
    reach = st["paper_magnitude_spacing_cm"]
    paper = published.rectangle()["max_cartesian_error_cm"]
    r = "; ".join(
        f"{m} reaches the paper's {paper[m]} cm (within 2×) at spacings ≤ {reach[m]:g} cm" if reach[m] is not None
        else f"{m} does not reach the paper's {paper[m]} cm at any spacing tried"
        for m in PLANNERS)
    return (f"Spacing study: the planner with the smallest max Cartesian error is, by spacing, {smallest}; {r}. "
            "The paper does not give its spacing, and the ranking depends on it.")


def _consistency_evidence(d) -> str:
    c = d["table1_consistency"]
    imp, pap = c["implied_max_cartesian_error_cm"], c["paper_max_cartesian_error_cm"]
    lo, hi = min(imp.values()), max(imp.values())
    ratio_lo = min(c["ratio"].values())
    text = (f"Table 1 consistency check: the paper's own mean joint errors (0.04–0.20 rad), put on the ideal UR5 "
            f"trajectory, move the tool by {_fmt(lo)}–{_fmt(hi)} cm, against the paper's published max Cartesian "
            f"errors of {min(pap.values())}–{max(pap.values())} cm")
    if ratio_lo > 10:
        text += f" (≥ {ratio_lo:.0f}×): the paper's Table 1 and its Fig. 5 cannot both describe the same arm and path."
    else:
        text += "."
    return text


def _gamma_w_evidence(d) -> str:
    cells = d["sensitivity"]["rows"].get("gamma_w", [])
    parts = [f"Γ_w {c['params']['gamma_w']:g}: band {_fmt(c['metrics'].get('band'))} rad, convergence "
             f"{_fmt(c['metrics'].get('convergence_time_s'))} s" for c in cells if c.get("metrics")]
    return ("Sensitivity of AFNNC's band to Γ_w (nominal plant, Table 2 base): " + "; ".join(parts)
            + ". The paper does not give the Γ_w, gains or arm of its Sec. 3.3 runs; our shared gains use Γ_w = "
            + f"{_fmt(d['load_change']['afnnc'].get('gamma_w'))}.")


def _initial_values_evidence(d) -> str:
    parts = []
    for row, label in (("w_init", "Ŵ(0)"), ("c_init", "c(0), κ(0)")):
        cells = d["sensitivity"]["rows"].get(row, [])
        for m, name in (("e1_mean_3s", "mean |e1| over 3–3.3 s"), ("e2_mean_5s", "mean |e2| over 5–5.3 s")):
            vals = [c.get("metrics", {}).get(m) for c in cells]
            bands = [c.get("metrics", {}).get("band") for c in cells]
            if not vals or None in vals or None in bands:
                continue
            spread = max(vals) - min(vals)
            parts.append(f"{label}, {name}: {', '.join(_fmt(v) for v in vals)} rad, spread {_fmt(spread)} rad = "
                         f"{100 * spread / max(bands):.2g} % of the band ({_fmt(max(bands))} rad)")
    return ("The settings' mean errors, and how far apart they are against the error band: " + "; ".join(parts)
            + ". Where the spread is a small fraction of the band, the settings barely differ in absolute terms "
              "although the ratio rule fails: these means are of the order of the paper's 1e-6 rad.")


def _convergence_evidence(d) -> str:
    cells = d["sensitivity"]["rows"].get("gamma_w", [])
    sat = [c.get("metrics", {}).get("saturated_0_05s") for c in cells]
    if not cells or None in sat:
        return _gamma_w_evidence(d)
    text = ("Torque at its limit during the first 0.5 s (fraction of steps, Γ_w settings 1–3): "
            + ", ".join(f"{100 * x:.0f} %" for x in sat) + ".")
    if min(sat) > 0.05:
        text += (" The initial error (0.05 rad) is taken up with saturated torque whatever Γ_w is, so the time to "
                 "reach 1e-3 rad measures the saturated start, not the adaptation.")
    return text + " " + _gamma_w_evidence(d)


def _fairness_evidence(d, exp, shared_ok, best_ok) -> str | None:
    if shared_ok is None or best_ok is None or shared_ok == best_ok:
        return None
    how = "confirmed" if best_ok else "not confirmed"
    return (f"Fairness check: at each controller's best grid point the claim is {how}, at the shared gains it is "
            f"{'confirmed' if shared_ok else 'not confirmed'}: the verdict depends on the baselines' own gains.")


# ----------------------------------------------------------------------------- rectangle claims
def _rect_claims(d) -> list[dict]:
    out = []
    rm = d["rectangle"]["methods"]
    sp = d["rectangle"]["spacing_cm"]
    st = d["spacing_study"]
    paper = published.rectangle()
    ev = [_spacing_evidence(d), _consistency_evidence(d)]

    cart = {m: rm[m]["max_cartesian_error_cm"] for m in PLANNERS}
    order = sorted(PLANNERS, key=cart.get)
    ok = order[0] == "bspline5"
    out.append(_claim(
        "rect_min_cartesian", "3.1",
        "The quintic B-spline (5-B) has the smallest max Cartesian error of the three planners "
        f"(paper: cubic {paper['max_cartesian_error_cm']['cubic']}, quintic {paper['max_cartesian_error_cm']['quintic']}, "
        f"5-B {paper['max_cartesian_error_cm']['bspline5']} cm).",
        "bspline5's max Cartesian error over the 200 sample instants is the smallest of the three, "
        f"at the default spacing ({sp:g} cm).",
        ok, {"max_cartesian_error_cm": cart, "order": " < ".join(f"{m} {_fmt(cart[m])}" for m in order)},
        evidence=None if ok else ev))
    per = [st["ranking"][i][0] == "bspline5" for i in range(len(st["spacings_cm"]))]
    ok = all(per)
    out.append(_claim(
        "rect_min_cartesian_every_spacing", "3.1",
        "The same, at every waypoint spacing (the paper does not give its spacing).",
        "bspline5 is the smallest at every spacing of the spacing study.",
        ok, {"smallest_per_spacing": {f"{s:g} cm": st["ranking"][i][0] for i, s in enumerate(st["spacings_cm"])}},
        evidence=None if ok else ev))

    pos = {m: max(abs(x) for x in rm[m]["mean_position_error_rad"]) for m in PLANNERS}
    vel = {m: max(abs(x) for x in rm[m]["mean_velocity_error_rad_s"]) for m in PLANNERS}
    ok = min(pos, key=pos.get) == "bspline5" and min(vel, key=vel.get) == "bspline5"
    out.append(_claim(
        "rect_min_mean_errors", "3.1 / Table 1",
        "5-B has the smallest mean position and velocity errors (Table 1: |mean| ≤ 0.09 rad and ≤ 0.09 rad/s, "
        "against up to 0.20 rad and 0.23 rad/s for the cubic).",
        "bspline5 has the smallest max over joints of |mean position error| and of |mean velocity error| "
        f"against the ideal joint trajectory, at {sp:g} cm.",
        ok, {"max_abs_mean_position_error_rad": pos, "max_abs_mean_velocity_error_rad_s": vel},
        evidence=None if ok else ev))
    per = []
    for i in range(len(st["spacings_cm"])):
        p = {m: st["max_abs_mean_position_error_rad"][m][i] for m in PLANNERS}
        v = {m: st["max_abs_mean_velocity_error_rad_s"][m][i] for m in PLANNERS}
        per.append(min(p, key=p.get) == "bspline5" and min(v, key=v.get) == "bspline5")
    ok = all(per)
    out.append(_claim(
        "rect_min_mean_errors_every_spacing", "3.1 / Table 1",
        "The same, at every waypoint spacing.",
        "bspline5 has the smallest max |mean position error| and max |mean velocity error| at every spacing.",
        ok, {"bspline5_smallest_per_spacing": {f"{s:g} cm": per[i] for i, s in enumerate(st["spacings_cm"])}},
        evidence=None if ok else ev))

    j2 = {m: rm[m]["jerk_squared_integral_total"] for m in PLANNERS}
    jumps = {m: rm[m].get("max_acceleration_jump_rad_s2", 0.0) for m in PLANNERS}
    # an acceleration jump at a via point is a jerk impulse: that planner's max |jerk| is unbounded
    jm = {m: (math.inf if jumps[m] > ACC_JUMP_TOL else rm[m]["max_jerk_max"]) for m in PLANNERS}
    ok = min(j2, key=j2.get) == "bspline5" and min(jm, key=jm.get) == "bspline5"
    out.append(_claim(
        "rect_smoothest", "3.1 / Fig. 4",
        "5-B is the smoothest of the three planners.",
        "bspline5 has the smallest ∫ jerk² dt (summed over joints) and the smallest max |jerk| (max over joints); "
        f"a planner whose acceleration jumps by more than {ACC_JUMP_TOL:g} rad/s² at a via point has an "
        "unbounded jerk there (an impulse), so its max |jerk| counts as infinite.",
        ok, {"jerk_squared_integral_total": j2, "max_jerk_rad_s3": {m: rm[m]["max_jerk_max"] for m in PLANNERS},
             "max_acceleration_jump_rad_s2": jumps}, evidence=None if ok else ev))

    ok = cart["quintic"] < cart["cubic"]
    out.append(_claim(
        "rect_degree", "3.1",
        "Among the polynomial planners, the higher the degree, the smaller the path error (quintic 0.028 < cubic 0.037 cm).",
        f"quintic's max Cartesian error is below cubic's at {sp:g} cm.",
        ok, {"max_cartesian_error_cm": {m: cart[m] for m in ("cubic", "quintic")}}, evidence=None if ok else ev))
    return out


# ----------------------------------------------------------------------------- sensitivity claims
def _sens(d, row):
    return d["sensitivity"]["rows"].get(row, [])


def _all_ok(cells) -> bool:
    return bool(cells) and all(c.get("status") in ("ok", "limits_exceeded") for c in cells)


def _sens_claims(d) -> list[dict]:
    out = []
    spread = {}
    for row in ("w_init", "c_init"):
        cells = _sens(d, row)
        if not _all_ok(cells):
            spread[row] = None
            continue
        for m in ("e1_mean_3s", "e2_mean_5s"):
            vals = [c["metrics"].get(m) for c in cells]
            if any(v is None for v in vals) or min(vals) <= 0:
                spread[f"{row}:{m}"] = None
            else:
                spread[f"{row}:{m}"] = {"values_rad": vals, "max_over_min": max(vals) / min(vals)}
    ok = None if any(v is None for v in spread.values()) else all(
        v["max_over_min"] <= MAGNITUDE_FACTOR for v in spread.values())
    out.append(_claim(
        "sens_initial_values", "3.2 / Fig. 6–7",
        "The initial values Ŵ(0), c(0) and κ(0) barely change the tracking error (Fig. 6: 0.2/0.3/0.2e-5 rad on "
        "joint 1 over 3–3.3 s; 0.15/0.25/0.2e-5 rad on joint 2 over 5–5.3 s).",
        "Across the three settings of the Ŵ(0) row, and of the c(0)-with-κ(0) row, the largest mean |e1| over "
        "[3, 3.3) s and mean |e2| over [5, 5.3) s are each within 2× of the smallest.",
        ok, spread, evidence=None if ok is not False else [_initial_values_evidence(d)]))

    cells = _sens(d, "gamma_w")
    if _all_ok(cells):
        conv = [c["metrics"].get("convergence_time_s") for c in cells]
        band = [c["metrics"].get("band") for c in cells]
        ok = None if None in (conv[0], conv[2], band[0], band[2]) else (conv[2] < conv[0] and band[2] < band[0])
        sp = published.sensitivity()
        nums = {"gamma_w": [c["params"]["gamma_w"] for c in cells], "convergence_time_s": conv, "band_rad": band,
                "paper": {"small": {"convergence_time_s": sp["gamma_w_small"]["convergence_time_s"],
                                    "band_rad": sp["gamma_w_small"]["band_rad"]},
                          "large": {"convergence_time_s": sp["gamma_w_large"]["convergence_time_s"],
                                    "band_rad": sp["gamma_w_large"]["band_rad"]}}}
    else:
        ok, nums = None, {}
    out.append(_claim(
        "sens_gamma_w", "3.2 / Fig. 8(a)",
        "A larger Γ_w converges faster (about 0.14 s at the small Γ_w, 0.07 s at the large one) with a smaller "
        "band (±0.1e-3 rad against ±0.3e-4 rad).",
        "With Γ_w = 2e4 (setting 3) the convergence time to 1e-3 rad (max over joints) is shorter and the band "
        "over [2, 20) s (max over joints) is smaller than with Γ_w = 1e3 (setting 1).",
        ok, nums, evidence=None if ok is not False else [_convergence_evidence(d)]))

    cells = _sens(d, "gamma_c")
    if _all_ok(cells):
        m12 = [c["metrics"].get("max_e_1_2s") for c in cells]
        ok = None if None in m12 else (m12[2] > m12[0] and m12[2] > m12[1])
        nums = {"gamma_c": [c["params"]["gamma_c"] for c in cells], "max_abs_error_1_2s_rad": m12,
                "paper_setting3_rad": published.sensitivity()["gamma_c_small"]["max_error_rad"]}
    else:
        ok, nums = None, {}
    out.append(_claim(
        "sens_gamma_c", "3.2 / Fig. 8(b)",
        "Too small Γ_c and Γ_κ give a larger error (max 0.9e-4 rad within 1–2 s at Γ_c = Γ_κ = 10).",
        "With Γ_c = Γ_κ = 10 (setting 3) max |e| over [1, 2) s (max over joints) is larger than with 200 and 50.",
        ok, nums, evidence=None if ok is not False else ["no explanation found in our runs"]))
    return out


# ----------------------------------------------------------------------------- comparison claims
def _values(d, exp, metric, variant) -> dict | None:
    """{controller: value} for the four compared controllers, or None if one is missing."""
    out = {}
    for c in FOUR:
        if variant == "shared":
            r = d[exp]["runs"].get(c, {})
            if r.get("status") not in ("ok", "limits_exceeded"):
                return None
            v = r.get("metrics", {}).get(metric)
        else:
            b = d["fairness"][exp]["best"].get(c)
            if b is None:
                return None
            v = b["metrics"].get(metric)
        if v is None:
            return None
        out[c] = v
    return out


_VARIANTS = (("shared", "shared gains"), ("best", "each controller's best"))


def _friction_claims(d) -> list[dict]:
    out = []
    paper = published.friction_bands()
    verdicts = {}
    for var, label in _VARIANTS:
        band = _values(d, "friction_step", "band", var)
        if band is None:
            ok, nums = None, {}
        else:
            smallest = min(band, key=band.get) == "afnnc"
            mag = _at_magnitude(band["afnnc"], max(paper["afnnc"]))
            ok = smallest and mag
            order = sorted(band, key=band.get)
            nums = {"band_rad_max_over_joints": band, "order": _order_text(order, band),
                    "afnnc_over_paper": band["afnnc"] / max(paper["afnnc"])}
        verdicts[var] = ok
        out.append(_claim(
            f"friction_afnnc_band_{var}", "3.3 / Fig. 9",
            "After the friction step AFNNC has the smallest error band of the four, ±0.2e-5 rad on both joints.",
            "afnnc's band over [10.5, 20) s (max over joints) is the smallest of afnnc, rbf, ntsm, smc, and within "
            "2× of the paper's 2e-6 rad.",
            ok, nums, variant=label))
    for c in out[-2:]:
        if c["verdict"] == NOT_CONFIRMED:
            c["evidence"] = [e for e in (_fairness_evidence(d, "friction_step", verdicts["shared"], verdicts["best"]),
                                         _gamma_w_evidence(d)) if e]
    # the paper's ordering of the friction bands: joint 2 has all four; joint 1 afnnc < rbf < the other two
    for var, label in _VARIANTS:
        j1 = _values(d, "friction_step", "band.j1", var)
        j2 = _values(d, "friction_step", "band.j2", var)
        if j1 is None or j2 is None:
            ok, nums = None, {}
        else:
            want2 = sorted(FOUR, key=lambda c: paper[c][1])
            got2 = sorted(FOUR, key=j2.get)
            ok1 = j1["afnnc"] < j1["rbf"] < min(j1["ntsm"], j1["smc"])
            ok = got2 == want2 and ok1
            nums = {"joint2_ours": _order_text(got2, j2), "joint2_paper": " < ".join(_name(c) for c in want2),
                    "joint1_ours": _order_text(sorted(FOUR, key=j1.get), j1),
                    "joint1_paper": "AFNNC < RBF < NTS, MAC"}
        verdicts[f"o{var}"] = ok
        out.append(_claim(
            f"friction_order_{var}", "3.3 / Fig. 9",
            "The friction-step bands order the controllers AFNNC < RBF < MAC < NTS on joint 2 (±0.2e-5, ±0.3e-4, "
            "±0.35e-4, ±0.4e-4 rad), and AFNNC < RBF < NTS, MAC on joint 1.",
            "Our bands over [10.5, 20) s give the same order on joint 2, and on joint 1 afnnc < rbf < both ntsm and smc.",
            ok, nums, variant=label))
    for c in out[-2:]:
        if c["verdict"] == NOT_CONFIRMED:
            e = _fairness_evidence(d, "friction_step", verdicts["oshared"], verdicts["obest"])
            c["evidence"] = [e] if e else ["no explanation found in our runs"]
    return out


def _load_claims(d) -> list[dict]:
    out = []
    t3 = published.table3()
    cols = (("jump_5s", 0, "jump error at 5 s"), ("jump_17s", 1, "jump error at 17 s"),
            ("steady_state", 2, "steady-state error"))
    verdicts = {}
    for var, label in _VARIANTS:
        vals = {k: _values(d, "load_change", k, var) for k, _, _ in cols}
        if any(v is None for v in vals.values()):
            ok, nums = None, {}
        else:
            smallest = all(min(vals[k], key=vals[k].get) == "afnnc" for k, _, _ in cols)
            below = all(vals[k]["afnnc"] <= MAGNITUDE_FACTOR * t3["afnnc"][i] for k, i, _ in cols)
            ok = smallest and below
            nums = {k: {"ours": vals[k], "paper_afnnc": t3["afnnc"][i]} for k, i, _ in cols}
        verdicts[var] = ok
        out.append(_claim(
            f"load_afnnc_{var}", "3.3 / Table 3",
            "Under the load change AFNNC has the smallest jump errors (2e-4 rad at 5 s, 0.6e-3 rad at 17 s) and the "
            "smallest steady-state error (0.5e-4 rad).",
            "In each Table 3 column (max over joints) afnnc is the smallest of the four and at most 2× Table 3's "
            "AFNNC figure.",
            ok, nums, variant=label))
    for c in out[-2:]:
        if c["verdict"] == NOT_CONFIRMED:
            e = _fairness_evidence(d, "load_change", verdicts["shared"], verdicts["best"])
            c["evidence"] = [e] if e else ["no explanation found in our runs"]
    for k, i, label_col in cols:
        want = sorted(FOUR, key=lambda c: t3[c][i])
        vv = {}
        for var, label in _VARIANTS:
            vals = _values(d, "load_change", k, var)
            if vals is None:
                ok, nums = None, {}
            else:
                got = sorted(FOUR, key=vals.get)
                ok = got == want
                nums = {"ours": _order_text(got, vals), "paper": _order_text(want, {c: t3[c][i] for c in FOUR})}
            vv[var] = ok
            out.append(_claim(
                f"load_order_{k}_{var}", "3.3 / Table 3",
                f"Table 3's order of the four controllers by {label_col}: " + " < ".join(_name(c) for c in want) + ".",
                f"Sorting our {label_col} (max over joints) gives the same order.",
                ok, nums, variant=label))
        for c in out[-2:]:
            if c["verdict"] == NOT_CONFIRMED:
                e = _fairness_evidence(d, "load_change", vv["shared"], vv["best"])
                c["evidence"] = [e] if e else ["no explanation found in our runs"]
    return out


def _fnn_claim(d) -> list[dict]:
    paper = published.fnn_response()
    r = d["load_change"]["runs"].get("afnnc", {})
    m = r.get("metrics", {})
    times = [m.get("approx_response_5s"), m.get("approx_response_17s")]
    rbf = d["load_change"]["runs"].get("rbf", {}).get("metrics", {})
    if r.get("status") not in ("ok", "limits_exceeded") or any(t is None for t in times):
        ok = None if r.get("status") not in ("ok", "limits_exceeded") else False
    else:
        ok = max(times) <= MAGNITUDE_FACTOR * paper["response_time_s"]
    nums = {"afnnc_response_time_s": {"5 s": times[0], "17 s": times[1]},
            "rbf_response_time_s": {"5 s": rbf.get("approx_response_5s"), "17 s": rbf.get("approx_response_17s")},
            "band_nm": paper["error_band_nm"], "paper_response_time_s": paper["response_time_s"]}
    ev = []
    if ok is False:
        ev = [("The response time counts until |F − F̂| is back within ±2 N·m and stays there for 0.1 s "
               "(docs/method.md §6); the paper does not define it, nor give Γ_w, the network input, or the arm, "
               "all of which set how fast Ŵ re-adapts after the payload jump. " + _gamma_w_evidence(d))]
    return [_claim(
        "fnn_response", "3.3 / Fig. 10(b)",
        "After the load jumps the FNN's approximation error settles within 0.03 s and stays within ±2 N·m.",
        "afnnc's response time (max over joints) after both load jumps is at most 2 × 0.03 s = 0.06 s.",
        ok, nums, evidence=ev)]


def judge(d: dict) -> list[dict]:
    """Every claim of the paper's evaluation with its verdict, rule and deciding numbers."""
    return _rect_claims(d) + _sens_claims(d) + _friction_claims(d) + _load_claims(d) + _fnn_claim(d)
