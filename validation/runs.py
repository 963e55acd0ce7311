"""Table I and the run directories: the paper's table, running `grancyl run` on a scene (with
a time budget, continuing from checkpoints) and reading what a run wrote (its time series and
wall-time log). Shared by run_validation.py and sensitivity.py."""

import csv
import datetime
import json
import os
import signal
import subprocess
import time

import h5py
import numpy as np


REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


# The repository's copy of the paper's Table I (blanks filled), so results never depend on
# what else the machine holds.
TABLE1 = os.path.join(REPO, "validation", "table1.csv")


def log(msg):
    print(f"[validation] {msg}", flush=True)


def read_table1():
    rows = {}
    with open(TABLE1) as f:
        lines = [ln for ln in f if not ln.startswith("#")]
    for row in csv.DictReader(lines):
        rows[row["id"]] = row
    return rows


def paper_bands(text):
    """'17->11' -> (17, 11); '6' -> (6, 6); '-' -> (0, 0); '2 (partial)' -> (2, 2)."""
    text = text.strip()
    if text in ("-", ""):
        return (0, 0)
    text = text.split("(")[0].strip()
    if "->" in text:
        a, b = text.split("->")
        return (int(a), int(b))
    return (int(text), int(text))


RADIAL_NAMES = {"P": "P (permanent)", "T": "T (transient)", "I": "I (inverted)", "-": "none"}


def run_dir_revolutions(run_dir):
    ts = os.path.join(run_dir, "timeseries.h5")
    if not os.path.exists(ts):
        return 0.0
    try:
        d = read_timeseries(ts)
    except Exception:  # noqa: BLE001 - a damaged file: grancyl run recovers it
        return 0.0
    return float(d["revolutions"][-1]) if len(d["revolutions"]) else 0.0


def wait_through_interrupts(proc):
    """Waits for grancyl to checkpoint and end, however often Ctrl-C is pressed meanwhile."""
    while True:
        try:
            return proc.wait()
        except KeyboardInterrupt:
            log("grancyl is writing its checkpoint; waiting for it to end")


def run_scene(binary, scene, run_dir, target, threads, nice, deadline, stop=None):
    """Run (or continue) `scene` in `run_dir` up to `target` revolutions. Returns 'finished',
    'paused' (deadline reached or `stop`, a threading.Event, set: SIGINT, grancyl checkpoints
    and stops) or 'failed'."""
    os.makedirs(run_dir, exist_ok=True)
    have = run_dir_revolutions(run_dir)
    if have >= target - 1e-6:
        log(f"{run_dir}: already at {have:.2f} revolutions (target {target:g})")
        return "finished"
    if deadline is not None and time.time() >= deadline:
        log(f"{run_dir}: time budget spent, not started")
        return "paused"
    cmd = [binary, "run", scene, "--revolutions", repr(float(target)), "--out", run_dir,
           "--threads", str(threads)]
    if nice:
        cmd = ["nice", "-n", str(nice)] + cmd
    log(f"{run_dir}: {have:.2f} -> {target:g} revolutions: {' '.join(cmd)}")
    t0 = time.time()
    status = "failed"
    with open(os.path.join(run_dir, "run.log"), "a") as out:
        out.write(f"# validation: {' '.join(cmd)} at {datetime.datetime.now().isoformat()}\n")
        out.flush()
        env = dict(os.environ)
        # Sleeping (not spinning) OpenMP waits: the cores are shared, and a spinning thread
        # steals time from its partner; results do not depend on it (docs/model.md).
        env.setdefault("OMP_WAIT_POLICY", "PASSIVE")
        # A session of its own: a Ctrl-C at the terminal reaches this script alone, which
        # passes on exactly one SIGINT (a second one would stop grancyl before its checkpoint).
        proc = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT, env=env,
                                start_new_session=True)
        sent = False
        try:
            while True:
                try:
                    rc = proc.wait(timeout=2.0)
                    break
                except subprocess.TimeoutExpired:
                    pass
                if not sent and ((stop is not None and stop.is_set()) or (deadline is not None and time.time() >= deadline)):
                    log(f"{run_dir}: time budget reached or stop requested, asking grancyl to "
                        "checkpoint and stop")
                    proc.send_signal(signal.SIGINT)
                    sent = True
        except KeyboardInterrupt:
            # One SIGINT only: a second one stops grancyl before its checkpoint.
            if not sent:
                proc.send_signal(signal.SIGINT)
                sent = True
            rc = wait_through_interrupts(proc)
        finally:
            # Whatever ended this loop, grancyl is not left running on its own.
            if proc.poll() is None:
                if not sent:
                    proc.send_signal(signal.SIGINT)
                    sent = True
                rc = wait_through_interrupts(proc)
    t1 = time.time()
    got = run_dir_revolutions(run_dir)
    # After the SIGINT sent above grancyl checkpoints and then ends as the signal would.
    if rc == 0 or (sent and rc in (-signal.SIGINT, 128 + signal.SIGINT)):
        status = "finished" if got >= target - 1e-6 else "paused"
    with open(os.path.join(run_dir, "wall_log.jsonl"), "a") as f:
        f.write(json.dumps({"start": t0, "end": t1, "rc": rc, "target_revolutions": target,
                            "threads": threads, "from_revolutions": have,
                            "to_revolutions": got}) + "\n")
    log(f"{run_dir}: {status} at {got:.2f} revolutions after {t1 - t0:.0f} s (exit {rc})")
    return status


def wall_time(run_dir):
    """Total wall seconds of all runs in this directory, revolutions per minute, and the
    revolution the logged segments reach (a segment is logged when its `grancyl run` exits, so
    one still running is not in the total)."""
    path = os.path.join(run_dir, "wall_log.jsonl")
    total, revs, upto = 0.0, 0.0, 0.0
    if os.path.exists(path):
        with open(path) as f:
            for line in f:
                line = line.strip()
                if not line:
                    continue
                e = json.loads(line)
                total += e["end"] - e["start"]
                if "to_revolutions" in e and "from_revolutions" in e:
                    revs += max(0.0, e["to_revolutions"] - e["from_revolutions"])
                    upto = max(upto, e["to_revolutions"])
    rate = revs / (total / 60.0) if total > 0 and revs > 0 else float("nan")
    return total, rate, upto


def read_timeseries(path):
    with h5py.File(path, "r", libver="latest", swmr=True) as f:
        g = f["timeseries"]
        n = min(g[k].shape[0] for k in g)  # complete rows only (the writer extends step last)
        d = {k: np.asarray(g[k][:n]) for k in ("step", "time", "revolutions", "s_a", "s_r",
                                                 "kinetic_energy", "bands")}
        bid = f.attrs.get("build_id", "")
        d["build_id"] = bid.decode() if isinstance(bid, bytes) else str(bid)
        if "particle_steps_per_second" in g:
            d["psps"] = np.asarray(g["particle_steps_per_second"][:n])
        if "profiles" in f and "axial" in f["profiles"]:
            d["axial"] = np.asarray(f["profiles/axial"][:n])
    return d
