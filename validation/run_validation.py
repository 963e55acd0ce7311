#!/usr/bin/python3
"""Reproduce Table I of Rapaport (2007): run a chosen set of its scenes, classify the radial and
axial outcomes from each run's timeseries.h5 and write a validation report.

    /usr/bin/python3 validation/run_validation.py --runs E,M,P,D --revolutions 40 --threads 2
    /usr/bin/python3 validation/run_validation.py --tiny --build build     # CI smoke test

Run directories live under a work directory (--work, else $GRANCYL_VALIDATION_WORK, else
validation/work); a run that is already there continues from its newest checkpoint
(`grancyl run` resumes bit for bit), so the revolutions add up over sittings.  The wall time of
every `grancyl run` invocation is appended to DIR/wall_log.jsonl.

Needs h5py and numpy (Debian: python3-h5py python3-numpy); matplotlib is optional (overlay plots
of all runs); the per-run plots come from `grancyl-client plot --file`.

This file is the command line; the work is in runs.py (Table I, running grancyl, reading its
output), outcomes.py (how outcomes are classified), wall_drive.py (the wall's torque budget),
figures.py and report.py. SIGTERM checkpoints the running simulation and writes the report.
"""

import argparse
import os
import shutil
import signal
import sys
import tempfile
import threading
import time

import numpy as np

import wall_drive  # the curved wall's torque budget
from figures import (FINAL_VIEW_REVS, band_plot, client_plots, early_plot, final_views, find_client,
                     overlay_plots)
from outcomes import (SETTLE, band_history, checkpoint_sr, classify_bands, classify_radial,
                      early_phase, early_verdict, seed_spread, separated_radial, verdict)
from report import DEFAULT_TITLE, refresh_notes, refresh_rules, repeat_table, write_report
from runs import REPO, log, read_table1, read_timeseries, run_scene, wall_time
from standing import ReportError, refresh_standing, standing


DEFAULT_REPORT = os.path.join(REPO, "docs", "validation.md")
DEFAULT_NOTES = os.path.join(REPO, "validation", "notes.md")


TINY_SCENE = """# Tiny smoke-test scene for validation/run_validation.py --tiny (Table I #E forces, small drum).
name = "validation-tiny"
revolutions = 0.5

[drum]
diameter = 10.0
length = 10.0
omega = 0.2

[fill]
n = 200
initial = "mixed"
seed = 1

[output]
sample_interval = 0.025
checkpoint_interval = 0.25
"""


# The seed-to-seed spread of S_r across E, F and G (one parameter set, three seeds), averaged
# over the revolutions after the settling time, as docs/validation.md measured it (first to
# seventh sittings). Their run directories are gone; reports of runs without repeats of their
# own take this value unless E, F and G are among the runs, so that theta never falls silently
# to its floor of 0.03.
EFG_SEED_SPREAD = 0.0196


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", default="E,M,P,D", help="Table I run ids, comma separated; "
                    "ID:N overrides --revolutions for that run (E:30,M:25)")
    ap.add_argument("--revolutions", type=float, default=40.0, help="total revolutions per run")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--nice", type=int, default=10, help="nice level of the simulations (0: none)")
    ap.add_argument("--build", default="build", help="build directory with apps/grancyl")
    ap.add_argument("--work", default=None, help="work directory of run directories "
                    "(default $GRANCYL_VALIDATION_WORK or validation/work)")
    ap.add_argument("--report", default=None, help="report file (default docs/validation.md)")
    ap.add_argument("--images", default=None, help="PNG directory (default docs/images/validation)")
    ap.add_argument("--title", default=DEFAULT_TITLE, help="the report's heading (default: %(default)s)")
    ap.add_argument("--notes", default=None, help="markdown file appended to the report "
                    "(default validation/notes.md if it exists)")
    ap.add_argument("--budget-minutes", type=float, default=None,
                    help="stop (checkpoint and pause) the simulations after this much wall time")
    ap.add_argument("--no-run", action="store_true", help="only analyse existing run directories")
    ap.add_argument("--tiny", action="store_true", help="CI smoke test on a tiny scene, report to a temp dir")
    ap.add_argument("--seed-spread", type=float, default=EFG_SEED_SPREAD,
                    help="seed-to-seed spread of S_r for runs without repeats of their own when E, "
                         "F, G are not in the work directory (default %(default)s: E, F, G's, "
                         "measured in docs/validation.md; nan: none, theta at its floor)")
    ap.add_argument("--refresh-notes", action="store_true",
                    help="only replace the sitting notes in the existing report by --notes and "
                         "bring its rules (how outcomes were classified) and its standing (each "
                         "run's row from the report that simulated it furthest, under those rules: "
                         "validation/standing.py) up to date (runs nothing, reads no run "
                         "directory)")
    ap.add_argument("--allow-missing", action="store_true",
                    help="write the report (and its figures) even when some of --runs have no data "
                         "in the work directory; without it an existing report is left untouched")
    args = ap.parse_args(argv)

    if args.refresh_notes:
        report = args.report or DEFAULT_REPORT
        with open(args.notes or DEFAULT_NOTES) as f:
            if not refresh_notes(report, f.read()):
                log(f"{report} has no notes markers: regenerate it from the run directories instead")
                return 1
        if os.path.abspath(report) != DEFAULT_REPORT:
            return 0  # the standing and today's rules belong to the main report alone
        # The standing applies today's rules, so the report states them.
        log(f"rules {'refreshed' if refresh_rules(report) else 'already current'}: {report}")
        try:
            log(f"standing {'refreshed' if refresh_standing(report) else 'already current'}: {report}")
        except ReportError as err:
            log(f"standing not refreshed: {err}")
            return 1
        return 0

    build = args.build if os.path.isabs(args.build) else os.path.join(REPO, args.build)
    binary = os.path.join(build, "apps", "grancyl")
    if not args.no_run and not os.access(binary, os.X_OK):
        log(f"no grancyl binary at {binary} (build it: cmake --build {args.build} --target grancyl)")
        return 2
    table = read_table1()
    tmp_root = None
    if args.tiny:
        tmp_root = tempfile.mkdtemp(prefix="grancyl-validation-tiny-")
        args.work = args.work or os.path.join(tmp_root, "work")
        args.report = args.report or os.path.join(tmp_root, "validation.md")
        args.images = args.images or os.path.join(tmp_root, "images")
        scene = os.path.join(tmp_root, "tiny.toml")
        with open(scene, "w") as f:
            f.write(TINY_SCENE)
        # Two sittings (0.25 + 0.25 revolutions) exercise resuming from a checkpoint.
        plan = [("tiny", "E", scene, [0.25, 0.5]), ("tiny2", "E", scene, [0.5])]
        args.threads = 1  # 200 grains: a second thread only adds synchronisation
    else:
        args.work = args.work or os.environ.get("GRANCYL_VALIDATION_WORK") or \
            os.path.join(REPO, "validation", "work")
        args.report = args.report or DEFAULT_REPORT
        args.images = args.images or os.path.join(REPO, "docs", "images", "validation")
        plan = []
        for item in [x.strip() for x in args.runs.split(",") if x.strip()]:
            rid, _, revs = item.partition(":")  # "E:30" runs E to 30 revolutions
            tgt = [float(revs) if revs else args.revolutions]
            custom = os.path.join(REPO, "validation", "scenes", f"{rid}.toml")
            if rid in table:
                plan.append((rid, rid, os.path.join(REPO, "examples", "table1", f"{rid}.toml"), tgt))
            elif os.path.exists(custom):
                # A variant of a Table I run; its first line names it: "# ref: M".
                with open(custom) as f:
                    first = f.readline()
                ref = first.split("ref:", 1)[1].strip() if "ref:" in first else ""
                if ref not in table:
                    log(f"{custom}: first line must be '# ref: <Table I id>'")
                    return 2
                plan.append((rid, ref, custom, tgt))
            else:
                log(f"unknown run {rid!r} (neither Table I nor validation/scenes/{rid}.toml)")
                return 2
    args.work = os.path.abspath(args.work)
    os.makedirs(args.work, exist_ok=True)
    os.makedirs(args.images, exist_ok=True)
    deadline = time.time() + 60 * args.budget_minutes if args.budget_minutes else None

    # SIGTERM, or SIGHUP (a closed terminal; grancyl runs in a session of its own and does not
    # get it): checkpoint the running simulation and stop.
    stop = threading.Event()

    def on_term(signum, frame):  # noqa: ARG001
        stop.set()

    signal.signal(signal.SIGTERM, on_term)
    if signal.getsignal(signal.SIGHUP) != signal.SIG_IGN:  # left alone under nohup
        signal.signal(signal.SIGHUP, on_term)
    failed = []
    if not args.no_run:
        for rid, _, scene, targets in plan:
            for tgt in targets:
                st = run_scene(binary, scene, os.path.join(args.work, rid), tgt, args.threads,
                               args.nice, deadline, stop)
                if st == "failed":
                    failed.append(rid)
                    break
                if st == "paused":
                    break
            if stop.is_set():
                break

    # Analysis
    data, results = {}, []
    for rid, ref, scene, _ in plan:
        ts = os.path.join(args.work, rid, "timeseries.h5")
        if not os.path.exists(ts):
            log(f"{rid}: no timeseries.h5, skipped")
            continue
        d = read_timeseries(ts)
        if len(d["revolutions"]) < 2:
            log(f"{rid}: fewer than 2 samples, skipped")
            continue
        data[rid] = d
    missing = [rid for rid, *_ in plan if rid not in data]
    if missing and not args.tiny and not args.allow_missing and os.path.exists(args.report):
        # A lost or wrong work directory must not replace a report that weeks of runs produced.
        log(f"no data in {args.work} for {', '.join(missing)}: {args.report} and its figures "
            "left untouched (--allow-missing writes a report without them)")
        return 1
    groups = [["E", "F", "G"], ["M", "N"], ["P", "P-seed2"]] if not args.tiny else [["tiny", "tiny2"]]
    spreads = seed_spread(data, groups)
    client = find_client(build)
    if not client:
        log("grancyl-client not found: no per-run plots")
    for rid, ref, scene, _ in plan:
        if rid not in data:
            continue
        d = data[rid]
        t = d["revolutions"]
        # Runs without repeats of their own take the spread of E's (the paper's E, F, G).
        spread = spreads.get(rid, spreads.get(groups[0][0], args.seed_spread))
        # Measured here (a repeat group of this run's, or E, F, G), or the value given.
        spread_source = "measured" if rid in spreads or groups[0][0] in spreads else "given"
        rad = classify_radial(t, d["s_r"], spread)
        bands = classify_bands(t, d["bands"], d["s_a"])
        revs = float(t[-1])
        wall, rate, wall_upto = wall_time(os.path.join(args.work, rid))
        ck = checkpoint_sr(os.path.join(args.work, rid))
        if ck:
            ck["drive"] = wall_drive.drive_budget(os.path.join(args.work, rid))
        rad, pre_note = separated_radial(table[ref], rad, ck)
        v, notes = verdict(rid, table[ref], rad, bands, revs, pre_note, ck)
        plots = client_plots(client, os.path.join(args.work, rid, "timeseries.h5"), rid, args.images)
        bp = band_plot(d, rid, args.images)
        if bp:
            plots["bands"] = bp
        if not args.tiny and revs >= FINAL_VIEW_REVS:
            plots.update(final_views(binary, client, os.path.join(args.work, rid), rid, args.images))
        results.append({"id": rid, "ref": ref, "radial": rad, "bands": bands, "revs": revs,
                        "band_history": band_history(t, d["bands"]),
                        "wall": wall, "wall_upto": wall_upto, "rate": rate, "verdict": v,
                        "spread_source": spread_source, "notes": notes, "plots": plots, "ck": ck,
                        "steps": int(d["step"][-1]), "build_id": d.get("build_id", ""),
                        "ke": float(np.median(d["kinetic_energy"][t >= min(SETTLE, t[-1] / 2)])),
                        "mpsps": float(np.median(d["psps"][d["psps"] > 0]) / 1e6)
                        if "psps" in d and np.any(d["psps"] > 0) else float("nan"),
                        "seed_spread": spread,
                        "early": early_phase(d, rad), "early_verdict": early_verdict(table[ref], rad, revs, ck)})
        log(f"{rid}: {revs:.2f} revs, S_r peak {rad['peak']:+.4f} at {rad['peak_rev']:.1f}, "
            f"end {rad['end']:+.4f}, θ {rad['theta']:.4f}, radial {rad['outcome']}, bands {bands}, {v}")
    overlays = overlay_plots(data, args.images, "tiny-" if args.tiny else "all-") if data else {}
    ep = early_plot(data, args.images) if data and not args.tiny else None
    if ep:
        overlays["early"] = ep
    notes_path = args.notes or DEFAULT_NOTES
    notes_text = ""
    if not args.tiny and os.path.exists(notes_path):
        with open(notes_path) as f:
            notes_text = f.read()
    repeats = [row for grp in groups for row in repeat_table(data, grp, table)] if not args.tiny else \
        repeat_table(data, groups[0], {}, step=0.1, half=0.05)
    write_report(args.report, results, table, args.images, overlays, args, notes_text, repeats)
    if os.path.abspath(args.report) == DEFAULT_REPORT:
        try:
            refresh_standing(args.report)  # the main report carries every run's newest row
        except ReportError as err:
            log(f"standing not refreshed: {err}")
            failed.append("standing")

    ok = not failed and len(results) == len(plan)
    if args.tiny:
        # Every code path must have produced something.
        problems = []
        if len(results) != len(plan):
            problems.append(f"{len(plan) - len(results)} of {len(plan)} tiny runs have no data")
        for r in results:
            if abs(r["revs"] - 0.5) > 1e-3:
                problems.append(f"{r['id']} reached {r['revs']} revolutions, not 0.5")
        with open(args.report) as f:
            rep = f.read()
        if "How outcomes were classified" not in rep:
            problems.append("report lacks its classification section")
        if "### Repeats" not in rep:
            problems.append("report lacks its repeats table")
        if "the wall's torque budget" not in rep:
            problems.append("report lacks the wall's torque budget")
        # The standing must read back what the report says of each run.
        try:
            rows = {row["id"]: row for row in standing([args.report], tiny_ok=True)}
            for r in results:
                row = rows.get(r["id"])
                if row is None:
                    problems.append(f"standing: no row for {r['id']}")
                elif (row["simulated"], row["verdict_class"]) != (round(r["revs"], 1), r["verdict"]):
                    problems.append(f"standing: {r['id']} read as {row['simulated']} revolutions, "
                                    f"{row['verdict_class']!r}; the report has {r['revs']:.1f}, "
                                    f"{r['verdict']!r}")
            refresh_standing(args.report, [args.report], tiny_ok=True)
            with open(args.report) as f:
                rep2 = f.read()
            if rep2.find("## Standing") < 0 or rep2.find("## Standing") > rep2.find("## Outcomes"):
                problems.append("standing not written before the outcome table")
        except ReportError as err:
            problems.append(f"standing: {err}")
        for r in results:
            b = (r.get("ck") or {}).get("drive")
            # The rebuilt wall contacts must reproduce the checkpoint's own forces: they differ
            # only through the half-step offset of the stored velocities (force 2e-6 to 2e-4 of
            # the weight, torque ratio within 5e-4 of 1 in the Table I runs, 1.4e-4 and 2e-4
            # here); leaving out the normal damping alone gives 4e-3 and 3e-3 here.
            if not b:
                problems.append(f"{r['id']}: no wall torque budget")
            elif not (b["force_check"] < 1e-3 and abs(b["t_rebuilt_ratio"] - 1) < 1e-3):
                problems.append(f"{r['id']}: rebuilt wall forces differ from the checkpoint's "
                                f"(force {b['force_check']:.2e} of the weight, torque ratio "
                                f"{b['t_rebuilt_ratio']:.4f})")
        if client and not all(r["plots"] for r in results):
            problems.append("grancyl-client plot produced no PNG")
        # Resuming bit for bit: both runs are the same scene, one with a pause at 0.25 revs.
        if "tiny" in data and "tiny2" in data:
            a, b = data["tiny"], data["tiny2"]
            if len(a["s_r"]) != len(b["s_r"]) or not np.array_equal(a["s_r"], b["s_r"]):
                problems.append("resumed run differs from the straight run")
        for p in problems:
            log(f"tiny: FAIL: {p}")
        ok = ok and not problems
        if ok:
            shutil.rmtree(tmp_root, ignore_errors=True)
            log("tiny: OK")
        else:
            log(f"tiny: output kept in {tmp_root}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
