"""Pictures for the validation report: grancyl-client's per-run plots and rendered final views,
and matplotlib overlays (optional: without matplotlib these are skipped)."""

import math
import os
import shutil
import subprocess
import tempfile

import h5py
import numpy as np

from outcomes import EARLY_WINDOW, SMOOTH, running_mean
from runs import REPO, log


#                              portion of the run, extending over more than half its total length"
FINAL_VIEW_REVS = 100.0  # rendered final views only for runs long enough to have bands (PNGs are large)


# Panels of the early-phase figure: the paper's comparisons, each against E where it applies.
EARLY_GROUPS = (("fill series (Fig. 9)", ("E", "H", "I", "D")),
                ("Omega pairs (0.2 / 0.1)", ("E", "J", "K", "B", "L", "C")),
                ("k_g = 0", ("E", "M", "N", "O", "M-kgwall", "M-muwall")),
                ("size ratio b", ("E", "P", "P-oldfill", "Q")),
                ("k_n, gamma_s, size", ("E", "F", "G", "A", "R", "S")),
                ("presegregated", ("T", "U", "V")))


def find_client(build):
    for cand in (os.path.join(build, "client", "grancyl-client"),
                 os.path.join(REPO, "build", "client", "grancyl-client")):
        if os.path.isfile(cand) and os.access(cand, os.X_OK):
            return cand
    return shutil.which("grancyl-client")


def client_plots(client, ts_file, run_id, images_dir):
    """grancyl-client plot --file: copies its PNGs as images_dir/<run>-<name>.png. With the
    run's snapshots.h5 beside it, the surface profile of its last 10 frames too (Fig. 15)."""
    if not client:
        return {}
    tmp = tempfile.mkdtemp(prefix="grancyl-plot-")
    try:
        snaps = os.path.join(os.path.dirname(ts_file), "snapshots.h5")
        extra = ["--snapshot", snaps] if os.path.exists(snaps) else []
        r = subprocess.run([client, "plot", "--file", ts_file, "--out", tmp] + extra,
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=300)
        if r.returncode != 0 and extra:  # the snapshots unreadable: the time series' plots alone
            log(f"{run_id}: no surface profile ({r.stdout.strip()[-200:]})")
            r = subprocess.run([client, "plot", "--file", ts_file, "--out", tmp],
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=300)
        if r.returncode != 0:
            log(f"grancyl-client plot failed for {run_id} ({r.returncode}): {r.stdout.strip()}")
            return {}
        out = {}
        for name in sorted(os.listdir(tmp)):
            if name.endswith(".png"):
                dst = os.path.join(images_dir, f"{run_id}-{name}")
                shutil.copyfile(os.path.join(tmp, name), dst)
                out[name[:-4]] = dst
        return out
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def final_views(binary, client, run_dir, run_id, images_dir):
    """Rendered views of a run's newest checkpoint (the paper's Figs. 2, 4, 12): the full drum
    at an oblique angle, and the big and the small grains alone seen normal to the free
    surface, with the end slices trimmed as in the paper's S_a.  The checkpoint is turned into
    a one-frame H5MD file by a zero-length `grancyl run` that starts from it."""
    ckdir = os.path.join(run_dir, "checkpoints")
    if not client or not os.path.isdir(ckdir):
        return {}
    cks = sorted(f for f in os.listdir(ckdir) if f.startswith("ckpt-") and f.endswith(".h5"))
    if not cks:
        return {}
    ck = os.path.join(ckdir, cks[-1])
    tmp = tempfile.mkdtemp(prefix="grancyl-views-")
    try:
        # The run's scene with its fill replaced by the checkpoint, sampling at once.
        lines, in_fill = [], False
        with open(os.path.join(run_dir, "scene.toml")) as f:
            for line in f:
                head = line.strip()
                if head.startswith("["):
                    in_fill = head == "[fill]"
                    lines.append(line)
                    if in_fill:
                        lines.append('initial = "file"\n')
                        lines.append(f'from_file = "{ck}"\n')
                    continue
                key = head.split("=", 1)[0].strip()
                if in_fill and key in ("n", "blocks", "initial_speed", "seed", "initial", "from_file"):
                    continue
                if key == "snapshot_every":
                    line = "snapshot_every = 1\n"
                elif key == "sample_interval":
                    line = "sample_interval = 0.001\n"
                lines.append(line)
        scene = os.path.join(tmp, "scene.toml")
        with open(scene, "w") as f:
            f.writelines(lines)
        out = os.path.join(tmp, "out")
        r = subprocess.run([binary, "run", scene, "--revolutions", "0.001", "--out", out, "--threads", "1"],
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=300)
        snap = os.path.join(out, "snapshots.h5")
        if r.returncode != 0 or not os.path.exists(snap):
            log(f"{run_id}: no final views ({r.stdout.strip()[-300:]})")
            return {}
        # The one-frame file's clock is the restart's (step 0, revolution 0): the picture gives
        # the checkpoint's own revolution and step instead (--no-clock).
        label = run_id
        try:
            with h5py.File(ck, "r") as h:
                rev = float(h["state/phase"][()]) / (2 * math.pi)
                label = f"{run_id} at rev {rev:.1f} step {int(h['state/step'][()])}"
        except (OSError, KeyError):
            pass
        views = {"final-oblique": ["--view", "oblique"],
                 "final-top-big": ["--view", "top", "--species", "big", "--trim-ends", "0.1"],
                 "final-top-small": ["--view", "top", "--species", "small", "--trim-ends", "0.1"]}
        res = {}
        for name, opts in views.items():
            dst = os.path.join(images_dir, f"{run_id}-{name}.png")
            r = subprocess.run([client, "render", snap, "-o", dst, "--size", "900x340", "--supersample", "1",
                                "--run-id", label, "--no-clock"] + opts,
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=300)
            if r.returncode == 0 and os.path.exists(dst):
                res[name] = dst
            else:
                log(f"{run_id}: render {name} failed: {r.stdout.strip()[-300:]}")
        return res
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def pyplot():
    """matplotlib.pyplot with a file-only backend, or None (matplotlib is optional)."""
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except Exception:  # noqa: BLE001
        return None
    return plt


def band_plot(d, run_id, images_dir):
    """Band count against revolutions (raw samples and a running median), matplotlib."""
    plt = pyplot()
    if plt is None:
        return None
    t, b = d["revolutions"], d["bands"].astype(float)
    k = max(1, min(len(b) // 10, 41)) | 1
    med = np.array([np.median(b[max(0, i - k // 2):i + k // 2 + 1]) for i in range(len(b))])
    fig, ax = plt.subplots(figsize=(7, 3), dpi=100)
    ax.plot(t, b, ".", ms=2, color="0.6", label="per sample")
    ax.plot(t, med, "-", color="C0", lw=1.2, label=f"running median ({k} samples)")
    ax.set_xlabel("revolutions n_R")
    ax.set_ylabel("axial bands")
    ax.set_title(f"{run_id}: band count")
    ax.legend(fontsize=8)
    fig.tight_layout()
    path = os.path.join(images_dir, f"{run_id}-bands.png")
    fig.savefig(path)
    plt.close(fig)
    return path


def overlay_plots(data, images_dir, prefix):
    """S_r(t) and S_a(t) of all runs in one figure each (matplotlib, optional)."""
    plt = pyplot()
    if plt is None:
        log("matplotlib not available: no overlay plots")
        return {}
    out = {}
    # Many runs: 20 colours, then the same colours dashed, dotted, ...; the legend beside the
    # axes (inside it covered the curves and ran off the figure with some 25 runs).
    colours = plt.cm.tab20(np.linspace(0, 1, 20))
    styles = ["-", "--", ":", "-."]
    for key, label in (("s_r", "S_r"), ("s_a", "S_a")):
        fig, ax = plt.subplots(figsize=(9, 4.5), dpi=100)
        for k, (run_id, d) in enumerate(data.items()):
            ax.plot(d["revolutions"], d[key], lw=0.8, label=run_id, color=colours[k % 20],
                    ls=styles[(k // 20) % len(styles)])
        ax.axhline(0, color="k", lw=0.5)
        ax.set_xlabel("revolutions n_R")
        ax.set_ylabel(label)
        ax.set_xlim(left=0)
        ax.legend(fontsize=7, ncol=1 + len(data) // 16, loc="upper left", bbox_to_anchor=(1.01, 1),
                  borderaxespad=0)
        ax.set_title(f"{label}(t), all validation runs")
        path = os.path.join(images_dir, f"{prefix}{key}.png")
        fig.savefig(path, bbox_inches="tight")
        plt.close(fig)
        out[key] = path
    return out


def early_plot(data, images_dir):
    """Smoothed S_r over the early window, one panel per comparison of EARLY_GROUPS."""
    plt = pyplot()
    if plt is None:
        return None
    panels = [(title, [r for r in ids if r in data]) for title, ids in EARLY_GROUPS]
    panels = [(title, ids) for title, ids in panels if ids]
    if not panels:
        return None
    cols = min(2, len(panels))  # one panel alone fills the figure
    rows = (len(panels) + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(5 * cols + 1, 2.8 * rows + 0.6), dpi=100, sharex=True, squeeze=False)
    for ax, (title, ids) in zip(axes.flat, panels):
        for rid in ids:
            t, s_r = data[rid]["revolutions"], data[rid]["s_r"]
            w = t <= EARLY_WINDOW
            ax.plot(t[w], running_mean(t[w], s_r[w], SMOOTH), lw=1.0, label=rid)
        ax.axhline(0, color="k", lw=0.5)
        ax.axvspan(10, 20, color="0.9", lw=0, zorder=0)  # the paper's peaks "after some 10-20 revolutions"
        ax.set_xlim(0, EARLY_WINDOW)
        ax.set_title(title, fontsize=9)
        ax.set_ylabel("S_r (smoothed)")
        ax.legend(fontsize=7, ncol=2)
    for ax in axes.flat[len(panels):]:
        ax.set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel("revolutions n_R")
    fig.suptitle(f"Early radial segregation, first {EARLY_WINDOW:g} revolutions "
                 f"(grey: the paper's peak at 10-20)", fontsize=10)
    fig.tight_layout()
    path = os.path.join(images_dir, "early-s_r.png")
    fig.savefig(path)
    plt.close(fig)
    return path
