"""The unloading after a load reversal, measured against a modulus E (shared by
scripts/reproduction.py, section 4, and scripts/reversal_profile.py)."""
import statistics as st


def reversal_branch(d):
    """Rows of the first unloading: the CSV's `branch` column (MD, 1 = unloading) when it has one,
    else (static paths) the rows after the first fall of q/P until it rises again."""
    q = d["q_over_P"]
    if "branch" in d:
        b = d["branch"]
        k0 = b.index(1)  # the first unloading row is the reversal point
        return k0, [k for k in range(k0 + 1, len(b)) if b[k] == 1]
    k0 = next(k for k in range(len(q) - 1) if q[k + 1] < q[k])
    rows = []
    for k in range(k0 + 1, len(q)):
        if q[k] > q[k - 1]:
            break
        rows.append(k)
    return k0, rows


def unloading_profile(d, P, E):
    """For each unloading row, as drops from the reversal point: the q drop dq (in P), the secant
    (q_rev - q)/(eps_rev - eps) / E, the local tangent / E (least squares over the rows whose
    strain drop is within a factor 1.25 of the row's), the sliding fraction (nan without one)."""
    k0, rows = reversal_branch(d)
    e0, q0 = d["eps_a"][k0], d["q_over_P"][k0]
    slide = d.get("sliding_fraction")
    pts = [(e0 - d["eps_a"][k], q0 - d["q_over_P"][k], slide[k] if slide else float("nan"))
           for k in rows if e0 - d["eps_a"][k] > 0]
    out = []
    for de, dq, sl in pts:
        w = [(x, y) for x, y, _ in pts if de / 1.25 <= x <= de * 1.25]
        tan = float("nan")
        if len(w) >= 3:
            mx, my = st.mean(x for x, _ in w), st.mean(y for _, y in w)
            sxx = sum((x - mx) ** 2 for x, _ in w)
            tan = sum((x - mx) * (y - my) for x, y in w) / sxx * P / E if sxx > 0 else tan
        out.append({"de": de, "dq": dq, "secant": dq * P / de / E, "tangent": tan, "sliding": sl})
    return out


def within(profile, key, tol=0.05):
    """The longest run of consecutive rows with |key - 1| <= tol: (first dq, last dq), or None."""
    best, cur = None, None
    for p in profile:
        if abs(p[key] - 1) <= tol:
            cur = (cur[0], p["dq"]) if cur else (p["dq"], p["dq"])
            if not best or cur[1] - cur[0] > best[1] - best[0]:
                best = cur
        else:
            cur = None
    return best
