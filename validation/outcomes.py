"""How a run's outcome is classified against Table I: the thresholds (written into the report),
the radial outcome from S_r(t), band counts and their settling, the checkpoint measures (S_r
without the wall layer, in mixed slices, the wall-layer speed) and the verdicts. The report's
"How outcomes were classified" (report.py) states these rules in words."""

import math
import os

import h5py
import numpy as np

from paper_text import LATE_BANDS, LATE_BANDS_TEXT, LONG_ENOUGH, LONG_ENOUGH_PCT  # noqa: F401
from runs import paper_bands


# Classification parameters (written into the report; see classify_radial / classify_bands).
EARLY_WINDOW = 50.0  # revolutions: the "first 30-50 revolutions" in which the S_r peak is sought


SETTLE = 2.0  # revolutions ignored at the start (lattice start: S_r is not yet meaningful)


SMOOTH = 2.0  # revolutions: width of the running mean applied to S_r before peaks are taken


THETA_MIN = 0.03  # absolute floor of the "clearly non-zero" S_r threshold


SLIDING = 0.1  # wall-layer speed / wall speed below which the bed slides instead of turning


WALL_LAYER = 2.5  # the wall layer: grain centres within this of the outermost grain surface


MIXED_MIN = 0.2  # a slice "holds both species" when each is at least this fraction of its volume


AXIALLY_SEPARATED = 0.25  # presegregated runs with fewer grains than this in such slices


MIXED_MIN_PCT = 100 * MIXED_MIN


AXIALLY_SEPARATED_PCT = 100 * AXIALLY_SEPARATED


NOISE_FACTOR = 3.0  # threshold = max(THETA_MIN, NOISE_FACTOR * noise, NOISE_FACTOR * seed spread)


DECAY_FRACTION = 0.5  # T: the end value has fallen below this fraction of the peak


END_WINDOW_FRACTION = 0.1  # the end value is the mean over the last 10 % of the run ...


END_WINDOW_MIN = 5.0  # ... but over at least 5 revolutions


END_WINDOW_FRACTION_PCT = 100 * END_WINDOW_FRACTION


TRANSIENT_REVS = 400.0  # the paper's transients last "less than 200 revolutions" (run B), but


#                         grancyl's E (T in the paper) lost its core only at revolution 286:
#                         a positive S_r that has not decayed before this is only "P or T"
BAND_SUSTAIN = 5  # samples in a row with >= 2 bands before banding counts as begun


BAND_FINAL_SAMPLES = 20  # final band count: median over the last 20 samples


BAND_HOLD_REVS = 20.0  # a band count in the reported history held at least this long


BAND_SETTLED_FRACTION = 0.5  # the paper's rule (run B): no pattern change "during the latter


SA_DRIFT = 0.05  # settled bands: S_a steady within this over the latter half of the held count
BAND_MIN_REVS = 200.0  # the paper's bands take hundreds of revolutions to form
# LATE_BANDS, LONG_ENOUGH: paper_text.py (the runs whose bands came only "eventually").


EARLY_MIN_REVS = 10.0  # the paper's early peaks come "after some 10-20 revolutions"


EARLY_RISE = 0.9  # rise time: first revolution at which the smoothed S_r reaches 90 % of its peak


EARLY_AT = (25.0, 30.0)  # S_r and S_a "at 30 revolutions": means over this range


EARLY_RISE_PCT = 100 * EARLY_RISE


def running_mean(t, y, width):
    """Mean of y over the window [t - width/2, t + width/2] around every sample."""
    out = np.empty_like(y, dtype=float)
    for i, ti in enumerate(t):
        m = (t >= ti - width / 2) & (t <= ti + width / 2)
        out[i] = y[m].mean()
    return out


def sr_noise(t, s_r):
    """Noise of the smoothed S_r: the sample-to-sample fluctuation of S_r about its running
    mean (after SETTLE), divided by the square root of the samples in one smoothing window."""
    m = t >= SETTLE
    if m.sum() < 5:
        return float("nan")
    sm = running_mean(t[m], s_r[m], SMOOTH)
    per_window = max(1.0, SMOOTH / float(np.median(np.diff(t[m]))) + 1)
    return float(np.std(s_r[m] - sm) / math.sqrt(per_window))


def checkpoint_sr(run_dir):
    """S_r of the newest checkpoint two ways: the engine's reading of Eq. (7) (2-D spread of
    each species about its own centre of mass in the x-y plane) recomputed independently, and
    the formula read literally (variance of the scalar distance r from the axis)."""
    d = os.path.join(run_dir, "checkpoints")
    files = sorted(f for f in os.listdir(d) if f.startswith("ckpt-") and f.endswith(".h5")) \
        if os.path.isdir(d) else []
    if not files:
        return None
    with h5py.File(os.path.join(d, files[-1]), "r") as f:
        x, y, z = f["particles/x"][:], f["particles/y"][:], f["particles/z"][:]
        dia = f["particles/diameter"][:]
        sp = f["particles/species"][:]
        revs = float(f["state/phase"][()]) / (2 * math.pi)
        vx, vy = f["particles/vx"][:], f["particles/vy"][:]
        m = 1.0 / f["particles/inv_mass"][:]
        omega = float(f["state/omega"][()])
    # Does the bed turn with the wall or slip against it: the grains within 1.5 of the curved
    # wall (centres at r > R_max - 1.5, R_max the outermost centre) at the bottom of the drum
    # (azimuth -120 to -60 degrees, away from the flowing layer), their mean tangential velocity
    # over the wall's speed at their radius (1: carried along; about 0: sliding).
    rr = np.hypot(x, y)
    az = np.degrees(np.arctan2(y, x))
    outer = (rr > rr.max() - 1.5) & (az > -120) & (az < -60)
    vt = (x[outer] * vy[outer] - y[outer] * vx[outer]) / rr[outer]
    bed_turn = float(vt.mean() / (omega * rr[outer].mean())) if omega != 0 else float("nan")
    del m
    r = np.hypot(x, y)
    big, small, every = sp == 1, sp == 0, np.ones(len(sp), bool)
    v2 = lambda m: (x[m] ** 2 + y[m] ** 2).mean() - (x[m].mean() ** 2 + y[m].mean() ** 2)  # noqa: E731
    v1 = lambda m: (r[m] ** 2).mean() - r[m].mean() ** 2  # noqa: E731
    if big.sum() == 0 or small.sum() == 0:
        return None
    # The same S_r over the axial slices (width 2.5, as S_a's) that hold both species, each at
    # least MIXED_MIN of the slice's grain volume: an axially separated drum has pure slices,
    # whose beds differ in shape, and then the whole-drum S_r measures those shapes, not a core.
    sl = np.floor(z / 2.5).astype(int)
    sl -= sl.min()
    vol = dia ** 3
    vb = np.bincount(sl, weights=vol * big)
    vt = np.bincount(sl, weights=vol)
    frac = np.divide(vb, vt, out=np.zeros_like(vb), where=vt > 0)
    mixed_slice = (frac >= MIXED_MIN) & (frac <= 1 - MIXED_MIN)
    mixed = mixed_slice[sl]
    mixed_sr = float("nan")
    if (mixed & big).sum() > 10 and (mixed & small).sum() > 10:
        mixed_sr = float((v2(mixed & big) - v2(mixed & small)) / v2(mixed))
    # The grains against the curved wall: a grain touches it at a centre distance d_i
    # (docs/model.md), so big centres stay about 0.8 farther from it than small ones and the
    # outer layers count as small-rich even in an unsegregated bed, pulling the whole-drum S_r
    # down. The same S_r without the grains whose centres are within WALL_LAYER of the outermost
    # grain surface (the two grain layers next to the wall) says whether the interior has a core.
    gap = (r + dia / 2).max() - r
    inner, layer = gap > WALL_LAYER, gap <= WALL_LAYER
    interior_sr = float((v2(inner & big) - v2(inner & small)) / v2(inner)) \
        if (inner & big).sum() > 10 and (inner & small).sum() > 10 else float("nan")
    wall_big = float(vol[layer & big].sum() / vol[layer].sum()) if layer.any() else float("nan")
    return {"revs": revs, "com2d": float((v2(big) - v2(small)) / v2(every)),
            "mixed_sr": mixed_sr, "mixed_fraction": float(mixed.mean()),
            "interior_sr": interior_sr, "wall_big": wall_big,
            "big_volume": float(vol[big].sum() / vol.sum()),
            "scalar": float((v1(big) - v1(small)) / v1(every)),
            "r_big": float(r[big].mean()), "r_small": float(r[small].mean()),
            "bed_turn": bed_turn}


def classify_radial(t, s_r, seed_spread=float("nan")):
    """Radial outcome of one run; see the report's 'How outcomes were classified'."""
    res = {"peak_rev": float("nan"), "peak": float("nan"), "sign": "?", "end": float("nan"),
           "outcome": "?", "decided": False, "noise": float("nan"), "theta": float("nan")}
    m = t >= min(SETTLE, t[-1] / 2 if len(t) else 0)
    if m.sum() < 2:
        return res
    tt, ss = t[m], s_r[m]
    sm = running_mean(tt, ss, SMOOTH)
    noise = sr_noise(t, s_r)
    parts = [x for x in (noise, seed_spread) if np.isfinite(x)]
    theta = max([THETA_MIN] + [NOISE_FACTOR * x for x in parts])
    res["noise"], res["theta"] = noise, theta
    early = tt <= EARLY_WINDOW
    e_sm = sm[early]
    i_max, i_min = int(np.argmax(e_sm)), int(np.argmin(e_sm))
    if e_sm[i_max] >= -e_sm[i_min]:
        i = i_max
    else:
        i = i_min
    res["peak_rev"], res["peak"] = float(tt[early][i]), float(e_sm[i])
    res["sign"] = "+" if res["peak"] > theta else ("-" if res["peak"] < -theta else "0")
    end_w = max(END_WINDOW_MIN, END_WINDOW_FRACTION * tt[-1])
    end = float(ss[tt >= tt[-1] - end_w].mean())
    res["end"] = end
    peak_all = float(sm.max())
    if end < -theta:
        out = "I"
    elif np.max(np.abs(sm)) < theta:
        out = "none"
    elif end > theta and end >= DECAY_FRACTION * peak_all:
        out = "P"
    elif peak_all > theta and end < DECAY_FRACTION * peak_all:
        out = "T"
    else:
        out = "none"
    res["outcome"] = out
    # A positive S_r that is still there may yet decay (T) or invert (I: runs M, N invert when
    # the axial bands appear), so P is only decided after TRANSIENT_REVS.
    res["decided"] = not (out == "P" and tt[-1] < TRANSIENT_REVS)
    return res


def running_band_count(bands):
    """Median band count over each window of BAND_FINAL_SAMPLES samples (window i starts at
    sample i), 0 and 1 both as 0: no banding."""
    w = BAND_FINAL_SAMPLES
    med = np.array([np.median(bands[i:i + w]) for i in range(len(bands) - w + 1)])
    return np.where(med < 2, 0, med).astype(int)


def classify_bands(t, bands, s_a=None):
    """(initial, rev of onset, final, settled since) band counts; 0 = no banding. 'Settled
    since' is the revolution from which the band count (running median over BAND_FINAL_SAMPLES
    samples, so that a flickering count does not count as a change) stays at its final value,
    NaN unless that covers more than BAND_SETTLED_FRACTION of a run of at least BAND_MIN_REVS."""
    bands = np.asarray(bands, dtype=int)
    onset, initial = float("nan"), 0
    run = 0
    for i, b in enumerate(bands):
        run = run + 1 if b >= 2 else 0
        if run >= BAND_SUSTAIN:
            j = i - BAND_SUSTAIN + 1
            onset = float(t[j])
            initial = int(np.median(bands[j:i + 1]))
            break
    final = int(np.median(bands[-BAND_FINAL_SAMPLES:])) if len(bands) else 0
    if final < 2:
        final = 0
    settled = float("nan")
    if len(bands) >= BAND_FINAL_SAMPLES and float(t[-1]) >= BAND_MIN_REVS:
        w = BAND_FINAL_SAMPLES
        med = running_band_count(bands)
        changed = np.nonzero(med != final)[0]
        since = float(t[0]) if len(changed) == 0 else float(t[changed[-1] + w])
        held = float(t[-1]) - since
        # The pattern must be steady too, not only its count: S_a over the second half of the
        # held interval may drift by at most SA_DRIFT (a presegregated pair of halves that is
        # mixing keeps "2 bands" while S_a falls).
        steady = True
        if s_a is not None and len(s_a) == len(t):
            mid = since + held / 2
            drift = abs(float(np.mean(s_a[t >= t[-1] - END_WINDOW_MIN]))
                        - float(np.mean(s_a[(t >= mid - END_WINDOW_MIN) & (t <= mid)])))
            steady = drift <= SA_DRIFT
        if held > BAND_SETTLED_FRACTION * float(t[-1]) and held >= BAND_MIN_REVS and steady:
            settled = since
    return initial, onset, final, settled


def band_history(t, bands, hold=BAND_HOLD_REVS):
    """The sequence of band counts (running median over BAND_FINAL_SAMPLES samples, below 2 as
    none) that each held for at least `hold` revolutions, e.g. [3, 7, 5, 3]."""
    bands = np.asarray(bands, dtype=int)
    w = BAND_FINAL_SAMPLES
    if len(bands) < w:
        return []
    med = running_band_count(bands)
    tt = np.asarray(t[w - 1:], dtype=float)
    seq, start = [], 0
    for i in range(1, len(med) + 1):
        if i == len(med) or med[i] != med[start]:
            if tt[i - 1] - tt[start] >= hold and med[start] >= 2 and (not seq or seq[-1] != med[start]):
                seq.append(int(med[start]))
            start = i
    return seq


def separated_radial(ref, radial, ck):
    """A presegregated run that is still axially separated: the whole-drum S_r compares two
    pure beds of different shape (see checkpoint_sr), so its sign says nothing about a core.
    Returns the radial classification to use and a note, or the input and None."""
    if not (ref["initial"].strip() == "presegregated" and ck
            and ck["mixed_fraction"] < AXIALLY_SEPARATED):
        return radial, None
    what = (f"S_r {ck['mixed_sr']:+.3f} in those slices, the interface" if np.isfinite(ck["mixed_sr"])
            else "no slice holds both species")
    note = (f"radial: the whole-drum S_r ({radial['end']:+.3f}) compares the two pure halves' beds; "
            f"only {100 * ck['mixed_fraction']:.0f} % of the grains are in slices holding both "
            f"species ({what}), so there is no small-grain core: classified none")
    return dict(radial, outcome="none", sign="0", separated=True), note


def sliding_note(ck):
    note = f"the bed slides on the wall (wall-layer speed {ck['bed_turn']:.2f} of the wall's)"
    b = ck.get("drive")
    if b:
        note += (f"; the wall transmits μ_drive {b['mu_drive']:.3f} (its cap for small grains "
                 f"{b['mu_cap_small']:.2f}) and holds the bed's centre of mass {b['phi']:.1f}° from "
                 "below the axis (the wall's torque budget; what a k_g = 0 bed needs from the wall "
                 "to turn: docs/validation-sensitivity.md)")
    return note


def wall_layer_note(ck):
    return (f"the whole-drum S_r is negative only through the wall layer: without it S_r is "
            f"{ck['interior_sr']:+.3f} at revolution {ck['revs']:.0f}, no inverted core")


def verdict(run_id, ref, radial, bands, revs, pre_note=None, ck=None):
    """Compare with Table I. Returns text."""
    paper_r = ref["radial_outcome"].strip()
    p_init, p_final = paper_bands(ref["axial_bands"])
    paper_revs = float(ref["revolutions"])
    mine_r = {"none": "-"}.get(radial["outcome"], radial["outcome"])
    notes = []
    long_enough = revs >= LONG_ENOUGH * paper_revs
    if pre_note:
        notes.append(pre_note)
    sliding = bool(ck) and ck["bed_turn"] < SLIDING
    # A presegregated start has no early peak to expect and begins as two bands (its halves).
    presegregated = ref["initial"].strip() == "presegregated"
    # Radial outcome
    if sliding and paper_r in ("P", "T", "I"):
        r_ok = False
        what = (f"neither the paper's radial segregation nor its bands can be expected (neither "
                f"formed in {revs:.0f} revolutions)" if p_final >= 2 else
                f"the paper's radial segregation cannot be expected (it did not form in {revs:.0f} "
                "revolutions)")
        notes.append(sliding_note(ck) + ": with no flowing layer " + what)
        if np.isfinite(ck["interior_sr"]):
            notes.append(f"S_r without the wall layer {ck['interior_sr']:+.3f} at revolution "
                         f"{ck['revs']:.0f}")
    elif radial.get("separated"):
        # Still two pure beds: nothing radial can have formed yet, whatever the paper reports.
        # Bands settled with the halves still apart: by the paper's own rule no core will form.
        r_ok = (True if long_enough or np.isfinite(bands[3]) else None) if paper_r == "-" else None
    elif paper_r == "-":
        # "no measurable radial segregation" at any time: a clear early peak already disagrees.
        if radial["sign"] == "+" or mine_r in ("P", "T"):
            r_ok = False
            note = f"radial: S_r rises to {radial['peak']:+.3f} where the paper has none"
            # Where bands have formed, the slices holding both species show whether a core
            # still runs between them at the end (whole-drum S_r mixes in the pure slices).
            if ck and np.isfinite(ck["mixed_sr"]) and bands[2] >= 2:
                note += (f"; at revolution {ck['revs']:.0f} S_r {ck['mixed_sr']:+.3f} in the slices "
                         f"holding both species ({100 * ck['mixed_fraction']:.0f} % of the grains): "
                         + ("a small-grain core where the bands meet" if ck["mixed_sr"] > radial["theta"]
                            else "no core where the bands meet"))
            notes.append(note)
        elif mine_r == "I" or radial["sign"] == "-":
            # An inversion now, or a clear negative early extreme that has since faded: the
            # paper has "no measurable radial segregation" at any time.
            r_ok = False
            notes.append("radial: inverted where the paper has none" if mine_r == "I" else
                         f"radial: S_r falls to {radial['peak']:+.3f} early where the paper has none")
        else:
            r_ok = True if long_enough else None
    elif paper_r in ("P", "T"):
        if radial["sign"] != "+" and revs >= 20 and not presegregated:
            r_ok = False
            notes.append("radial: no early positive S_r peak (the paper's peaks at 10-20 revs)")
        elif mine_r == paper_r and radial["decided"]:
            r_ok = True
        elif mine_r == "I" and revs >= 20:
            r_ok = False
            notes.append("radial: inverted")
        elif not radial["decided"] or not long_enough:
            r_ok = None
            if radial["sign"] == "+":
                notes.append(f"early phase agrees: S_r peak {radial['peak']:+.3f} at revolution "
                             f"{radial['peak_rev']:.1f} (the paper's peak at 10-20 revolutions)")
        else:
            r_ok = False
            notes.append(f"radial: {mine_r} instead of {paper_r}")
    elif paper_r == "I":
        # Paper: weak normal radial segregation early, inverted once axial bands appear.
        interior = ck["interior_sr"] if ck else float("nan")
        known = bool(np.isfinite(interior))
        no_core = known and interior > -radial["theta"]
        if mine_r == "I" and bands[2] >= 2 and known and not no_core:
            r_ok = True
        elif mine_r == "I" and bands[2] >= 2 and not known:
            r_ok = None
            notes.append("bands with an inverted whole-drum S_r; no checkpoint to tell whether "
                         "there is a big-grain core inside (the wall layer alone inverts it)")
        elif radial["sign"] == "-" and bands[2] < 2 and revs >= 5 and no_core:
            r_ok = None
            notes.append(wall_layer_note(ck))
        elif radial["sign"] == "-" and bands[2] < 2 and revs >= 5:
            r_ok = False
            notes.append("radial: inverted from the start, before any bands (the paper: weakly "
                         "normal early, inverted when the bands appear)")
        elif mine_r == "I" and bands[2] >= 2:
            r_ok = None
            notes.append(f"bands with a whole-drum S_r of {radial['end']:+.3f}, the paper's M in its "
                         f"own measure; without the wall layer S_r is {interior:+.3f} at revolution "
                         f"{ck['revs']:.0f}: no big-grain core, so whether this is the paper's "
                         "inversion is open")
        elif long_enough or (bands[2] >= 2 and revs >= 2 * max(bands[1], 1)):
            r_ok = False
            notes.append("radial: not inverted although bands have formed" if bands[2] >= 2 else
                         "radial: inverted, but no bands formed (the paper's inversion comes with "
                         "its bands)" if mine_r == "I" else f"radial: {mine_r} instead of I")
        else:
            r_ok = None
    else:
        r_ok = None
    # Bands: compared at the paper's run length, or once settled by the paper's own rule
    b_init, b_onset, b_final, b_settled = bands
    settled = bool(np.isfinite(b_settled))
    tol = lambda n: max(1, round(0.25 * n))  # noqa: E731  (band counts vary between seeds)
    if revs < BAND_MIN_REVS and b_final == 0:
        a_ok = None
    elif settled and not long_enough and ref["id"].strip() in LATE_BANDS:
        a_ok = None
        mine = f"{b_final} settled since revolution {b_settled:.0f}" if b_final else (
            f"none in {revs:.0f} revolutions")
        notes.append(f"bands: {mine}; the paper's come only \"eventually\" in its "
                     f"{paper_revs:.0f} revolutions, so they are compared at that length")
    elif long_enough or settled:
        a_ok = abs(b_final - p_final) <= tol(p_final)
        how = "" if long_enough else f" (settled since revolution {b_settled:.0f})"
        mine = f"{b_final}{how}" if b_final else f"none in {revs:.0f} revolutions"
        if a_ok and not long_enough:
            notes.append(f"bands: {mine}, the paper's {p_final} within {tol(p_final)}")
        elif not a_ok and not long_enough and p_init != p_final and abs(b_final - p_init) <= tol(p_init):
            a_ok = None
            notes.append(f"bands: {mine}, the paper's initial {p_init}; its change to "
                         f"{p_final} came at some time before its revolution {paper_revs:.0f} "
                         "that it does not give")
        elif not a_ok:
            notes.append(f"bands: {mine} instead of {p_final}")
    else:
        a_ok = None
        if p_final == 0 and b_final >= 2 and revs >= BAND_MIN_REVS and not presegregated:
            a_ok = False
            notes.append(f"bands: {b_final} bands where the paper has none")
    if r_ok is False or a_ok is False:
        v = "disagrees"
    elif r_ok and a_ok:
        v = "agrees"
    elif r_ok and a_ok is None:
        v = "agrees so far (radial); not yet run long enough (bands)"
    else:
        v = "not yet run long enough"
    return v, notes


def differs_from_e(ref, table):
    """The Table I columns in which a run differs from E, as 'name=value' (E's repeats: 'seed')."""
    e = table["E"]
    if ref["id"] == "E" or ref.get("repeat_of", "").strip() == "E":
        return "–" if ref["id"] == "E" else "seed"
    cols = (("L", "L"), ("D", "D"), ("fill_rho", "ρ"), ("b", "b"), ("omega", "Ω"), ("initial", "start"),
            ("k_n", "k_n"), ("k_g", "k_g"), ("gamma_s_ss", "γ_s"))
    diff = [f"{sym} {ref[k].strip()}" for k, sym in cols if ref[k].strip() != e[k].strip()]
    return ", ".join(diff) if diff else "seed"


def early_phase(d, rad):
    """Early-phase figures of one run beyond classify_radial's peak: the rise time to
    EARLY_RISE of a positive peak, and mean S_r, S_a over EARLY_AT."""
    t, s_r, s_a = d["revolutions"], d["s_r"], d["s_a"]
    out = {"rise": float("nan"), "sr_at": float("nan"), "sa_at": float("nan"),
           "window": float(min(t[-1], EARLY_WINDOW))}
    m = (t >= EARLY_AT[0]) & (t <= EARLY_AT[1])
    if m.any() and t[-1] >= EARLY_AT[1] - 0.5:
        out["sr_at"], out["sa_at"] = float(s_r[m].mean()), float(s_a[m].mean())
    if np.isfinite(rad["peak"]) and rad["peak"] > 0:
        w = (t >= SETTLE) & (t <= EARLY_WINDOW)
        sm = running_mean(t[w], s_r[w], SMOOTH)
        hit = np.nonzero(sm >= EARLY_RISE * rad["peak"])[0]
        if len(hit):
            out["rise"] = float(t[w][hit[0]])
    return out


def early_verdict(ref, rad, revs, ck=None):
    """The early phase against the paper's text: normal (small core) S_r peaking after 10-20
    revolutions for Table I's P and T runs and, weakly, for its inverted M and N ('early in these
    runs weak normal radial segregation occurs'); none for its P, Q, T, V ('no measurable')."""
    paper = ref["radial_outcome"].strip()
    if revs < EARLY_MIN_REVS:
        return "too short", f"{revs:.0f} of the {EARLY_MIN_REVS:g} revolutions the paper's peak needs"
    if rad.get("separated"):
        return "agrees", "still axially separated: no mixed cross-section in which a core could form"
    if ref["initial"].strip() == "presegregated":
        return "agrees", ("presegregated start: the paper's early peak is that of mixed starts; early "
                          "on the whole-drum S_r compares the two halves' beds")
    expected = "0" if paper == "-" else "+"
    early_ck = bool(ck) and ck["revs"] <= EARLY_WINDOW + 1 and np.isfinite(ck["interior_sr"])
    if ck and ck["bed_turn"] < SLIDING and paper != "-":
        return "disagrees", (sliding_note(ck) + " and hardly flows" + (
                                 f"; without the wall layer S_r is {ck['interior_sr']:+.3f}"
                                 if early_ck else ""))
    if rad["sign"] == expected:
        return "agrees", ""
    if paper == "I":
        if early_ck and ck["interior_sr"] > rad["theta"]:
            return "agrees", (f"whole-drum S_r negative through the wall layer; without it "
                              f"{ck['interior_sr']:+.3f} at revolution {ck['revs']:.0f}: weakly normal")
        if early_ck and ck["interior_sr"] > -rad["theta"]:
            return "disagrees", (f"no core either way: whole-drum S_r negative through the wall layer, "
                                 f"without it {ck['interior_sr']:+.3f} at revolution {ck['revs']:.0f} "
                                 "(the paper: weakly normal first)")
        if early_ck:
            return "disagrees", (f"inverted inside as well: without the wall layer S_r "
                                 f"{ck['interior_sr']:+.3f} at revolution {ck['revs']:.0f} (the "
                                 "paper: weakly normal first)")
        if ck and np.isfinite(ck["interior_sr"]):
            return "undecided", (f"whole-drum S_r negative at once; the newest checkpoint, at revolution "
                                 f"{ck['revs']:.0f} (after the early window), has S_r "
                                 f"{ck['interior_sr']:+.3f} without the wall layer")
        return "disagrees", ("inverted at once; the paper: weakly normal first, inverted when the "
                             "bands appear (Table I's I is the banded state)")
    if expected == "0":
        return "disagrees", (f"clear S_r peak {rad['peak']:+.3f} where the paper measures none "
                             "(what it depends on: validation-sensitivity.md)")
    return "disagrees", ("no clear positive S_r peak" if rad["sign"] == "0" else "inverted")


def seed_spread(data, groups):
    """Std of S_r across seed repeats at common revolutions, averaged over time."""
    out = {}
    for grp in groups:
        have = [g for g in grp if g in data]
        if len(have) < 2:
            continue
        tmax = min(data[g]["revolutions"][-1] for g in have)
        grid = np.arange(SETTLE, tmax, 0.5)
        if len(grid) < 3:
            continue
        ys = [np.interp(grid, data[g]["revolutions"], data[g]["s_r"]) for g in have]
        s = float(np.mean(np.std(np.vstack(ys), axis=0, ddof=1)))
        for g in have:
            out[g] = s
    return out
