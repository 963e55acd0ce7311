#!/usr/bin/env python3
"""The curved wall's drive: how much torque the wall gives the bed, and how close its contacts
are to the Coulomb cap mu |f_n|, read from a run's checkpoints.

    /usr/bin/python3 validation/wall_drive.py validation/work/E validation/work/M

Only the curved wall's tangential forces turn the bed about the drum axis: pair forces cancel
in pairs (each tangential force acts at the contact point, docs/model.md), the wall's normal
forces are radial and the smooth end caps push along z. In a steady state that torque
balances gravity's, T_wall = sum_i m_i g x_i (g along -y), which holds the bed's centre of mass
at the azimuth it flows at. T_wall is read directly from the checkpoint's per-grain forces and
torques; the wall contacts are also rebuilt from positions, velocities, spins and wall slips
with the engine's contact law (engine/src/contact_law.hpp), which splits the drive by species
and tells which contacts slide at their cap. The rebuilt total wall force is checked against
the checkpoint's (the sum of all contact forces, pairs cancelling): they differ only because
the stored velocities are a half step from those the forces saw.

Needs h5py and numpy (Debian: python3-h5py python3-numpy).
"""
import argparse
import math
import os
import sys

import h5py
import numpy as np

AT_CAP = 0.999  # a contact slides at its Coulomb cap when |f_s| >= this fraction of mu |f_n|
NO_SPRING = 1e-6  # k_g below this fraction of k_n counts as no spring between grains (M-kgwall's 1e-6)


def checkpoint_files(run_dir):
    d = os.path.join(run_dir, "checkpoints")
    if not os.path.isdir(d):
        return []
    return [os.path.join(d, f) for f in sorted(os.listdir(d))
            if f.startswith("ckpt-") and f.endswith(".h5")]


def read_checkpoint(path):
    """Particle arrays and the resolved scene parameters (scene/physics) of one checkpoint."""
    names = ("x", "y", "z", "vx", "vy", "vz", "wx", "wy", "wz", "uwx", "uwy", "uwz",
             "fx", "fy", "tz", "diameter", "species", "inv_mass", "id")
    with h5py.File(path, "r") as f:
        ck = {k: f["particles/" + k][:] for k in names}
        if "wall_contacts/id" in f:  # slips of the lattice wall's contacts
            ck["wall_slips"] = {(int(i), int(s)): u for i, s, u in zip(
                f["wall_contacts/id"][:], f["wall_contacts/site"][:], f["wall_contacts/u"][:])}
        physics = f["scene/physics"][()].decode()
        ck["omega"] = float(f["state/omega"][()])
        ck["revs"] = float(f["state/phase"][()]) / (2 * math.pi)
        ck["wall_angle"] = float(f["state/wall_angle"][()]) if "state/wall_angle" in f \
            else math.copysign(float(f["state/phase"][()]), ck["omega"])
        ck["grow"] = float(f["state/grow"][()])
    ck["par"] = dict(line.split(" = ", 1) for line in physics.splitlines() if " = " in line)
    return ck


def wall_coefficients(ck):
    """The wall's contact coefficients as the engine resolves them (Eqs. 1-5)."""
    par = ck["par"]
    on = lambda key: par[key] == "true"  # noqa: E731
    friction = on("forces.wall_friction")
    mu = np.array([float(par["forces.mu_wall_small"]), float(par["forces.mu_wall_big"])]) \
        if friction else np.zeros(2)
    gamma_s = np.array([float(par["forces.gamma_s_wall_small"]),
                        float(par["forces.gamma_s_wall_big"])]) \
        if friction and on("forces.sliding_friction") else np.zeros(2)
    gamma_n = float(par["forces.gamma_n"]) if on("forces.normal_damping") else 0.0
    return float(par["forces.k_n"]), gamma_n, mu, gamma_s


def wall_spring(ck):
    """k_g at the wall as the engine applies it (0 without wall friction or springs)."""
    par = ck["par"]
    on = lambda key: par[key] == "true"  # noqa: E731
    return float(par["forces.k_g_wall"]) if on("forces.wall_friction") and on("forces.tangential_spring") else 0.0


def lattice_contacts(ck):
    """The wall's contacts for drum.wall = "grains", rebuilt independently of the engine's
    search (engine/src/wall_lattice.hpp): every lattice grain within 3 spacings of each grain
    near the wall, Eqs. (1)-(5) against a grain of diameter d_w moving with the wall, each
    with its stored slip."""
    par = ck["par"]
    R = float(par["drum.diameter"]) / 2
    L = float(par["drum.length"])
    d_w = float(par["drum.wall_grain_diameter"])
    periodic = par["drum.periodic"] == "true"
    n_phi = max(6, round(2 * math.pi * R / d_w))
    n_z = max(1, round(L / d_w))
    dphi, dz = 2 * math.pi / n_phi, L / n_z
    W, angle = ck["omega"], ck["wall_angle"]
    k_n, gamma_n, mu, gamma_s = wall_coefficients(ck)
    k_g = wall_spring(ck)
    x, y, z = ck["x"], ck["y"], ck["z"]
    d = ck["diameter"]
    dc_all = 0.5 * (ck["grow"] * d + d_w)
    near = R - np.hypot(x, y) < dc_all
    idx = np.nonzero(near)[0]
    off = np.arange(-3, 4)
    k = np.floor((np.arctan2(y[idx], x[idx]) - angle) / dphi)[:, None, None] + off[:, None]
    ring = np.floor(z[idx] / dz - 0.5)[:, None, None] + off[None, :]
    a = angle + k * dphi
    shape = (len(idx), len(off), len(off))  # grain, azimuth offset, ring offset
    bx = np.broadcast_to(R * np.cos(a), shape)
    by = np.broadcast_to(R * np.sin(a), shape)
    bz = np.broadcast_to((ring + 0.5) * dz, shape)
    ring = np.broadcast_to(ring, shape)
    valid = np.ones(shape, dtype=bool) if periodic else (ring >= 0) & (ring < n_z)
    r = np.stack([x[idx][:, None, None] - bx, y[idx][:, None, None] - by,
                  z[idx][:, None, None] - bz], -1)
    dist = np.linalg.norm(r, axis=-1)
    touch = valid & (dist < dc_all[idx][:, None, None])
    gi, ka, la = np.nonzero(touch)
    i = idx[gi]
    rij, dist = r[gi, ka, la], dist[gi, ka, la]
    bxy = np.stack([bx[gi, ka, la], by[gi, ka, la]], 1)
    sp = ck["species"].astype(int)[i]
    dc = dc_all[i]
    n = rij / dist[:, None]
    v = np.stack([ck["vx"][i] + W * bxy[:, 1], ck["vy"][i] - W * bxy[:, 0], ck["vz"][i]], 1)
    lever = d[i] / (d[i] + d_w)
    wbar = np.stack([lever * ck["wx"][i], lever * ck["wy"][i],
                     lever * ck["wz"][i] + (1 - lever) * W], 1)
    vn = (n * v).sum(1)
    fn = k_n * (dc - dist) - gamma_n * vn
    cap = mu[sp] * np.abs(fn)
    vs = v - vn[:, None] * n - np.cross(wbar, rij)
    vs_mag = np.linalg.norm(vs, axis=1)
    fs_mag = np.minimum(gamma_s[sp] * vs_mag, cap)
    ft = -(fs_mag / np.where(vs_mag > 0, vs_mag, 1.0))[:, None] * vs
    if k_g > 0:  # f_g = -k_g u, capped by mu |f_n|, with the contact's own slip
        kw = np.mod(k[gi, ka, 0], n_phi).astype(int)
        lw = (np.mod(ring[gi, ka, la], n_z) if periodic else ring[gi, ka, la]).astype(int)
        slips = ck.get("wall_slips", {})
        zero = np.zeros(3)
        u = np.array([slips.get((int(ck["id"][j]), int(l * n_phi + q)), zero)
                      for j, l, q in zip(i, lw, kw)]).reshape(-1, 3)
        fg_mag = k_g * np.linalg.norm(u, axis=1)
        scale = np.where(fg_mag > cap, cap / np.where(fg_mag > 0, fg_mag, 1.0), 1.0)
        ft = ft - (k_g * scale)[:, None] * u
    force = fn[:, None] * n + ft
    rc = np.stack([x[i], y[i], z[i]], 1) - lever[:, None] * rij  # the contact point
    # About the axis the normal force turns the bed too (it is not radial): torque r_c x f.
    return {"species": sp, "fn": fn, "ft": ft, "force": force, "cap": cap, "fs": fs_mag,
            "r_c": np.hypot(rc[:, 0], rc[:, 1]),
            "torque": rc[:, 0] * force[:, 1] - rc[:, 1] * force[:, 0], "mu": mu,
            "caps": 2 if k_g > 0 else 1}


def wall_contacts(ck):
    """The curved wall's contacts rebuilt as engine/src/boundary_forces.cpp wall_forces() does:
    an image grain of the grain's diameter on the wall surface, moving with the wall."""
    if ck["par"].get("drum.wall") == "grains":
        return lattice_contacts(ck)
    R = float(ck["par"]["drum.diameter"]) / 2
    W = ck["omega"]
    k_n, gamma_n, mu, gamma_s = wall_coefficients(ck)
    k_g = wall_spring(ck)
    sp = ck["species"].astype(int)
    x, y, z = ck["x"], ck["y"], ck["z"]
    rho = np.hypot(x, y)
    gap = R - rho
    dd = ck["grow"] * ck["diameter"]
    c = gap < dd
    x, y, z, rho, gap, dd, sp = x[c], y[c], z[c], rho[c], gap[c], dd[c], sp[c]
    nx, ny = x / rho, y / rho
    zero = np.zeros_like(x)
    rij = np.stack([-gap * nx, -gap * ny, zero], 1)      # r_i - r_image
    n = rij / gap[:, None]
    v = np.stack([ck["vx"][c] + W * R * ny, ck["vy"][c] - W * R * nx, ck["vz"][c]], 1)
    wbar = 0.5 * np.stack([ck["wx"][c], ck["wy"][c], ck["wz"][c] + W], 1)  # Eq. (4), d_j = d_i
    vn = (n * v).sum(1)
    fn = k_n * (dd - gap) - gamma_n * vn                  # Eqs. (1), (2)
    cap = mu[sp] * np.abs(fn)
    vs = v - vn[:, None] * n - np.cross(wbar, rij)        # Eq. (4)
    vs_mag = np.linalg.norm(vs, axis=1)
    fs_mag = np.minimum(gamma_s[sp] * vs_mag, cap)        # Eq. (3)
    ft = -(fs_mag / np.where(vs_mag > 0, vs_mag, 1.0))[:, None] * vs
    if k_g > 0:                                           # f_g = -k_g u, capped by mu |f_n|
        u = np.stack([ck["uwx"][c], ck["uwy"][c], ck["uwz"][c]], 1)
        fg_mag = k_g * np.linalg.norm(u, axis=1)
        scale = np.where(fg_mag > cap, cap / np.where(fg_mag > 0, fg_mag, 1.0), 1.0)
        ft = ft - (k_g * scale)[:, None] * u
    rc = np.stack([x, y, z], 1) - 0.5 * rij               # contact point, radius R - gap/2
    return {"species": sp, "fn": fn, "ft": ft, "force": fn[:, None] * n + ft,
            "cap": cap, "fs": fs_mag, "r_c": np.hypot(rc[:, 0], rc[:, 1]),
            "torque": rc[:, 0] * ft[:, 1] - rc[:, 1] * ft[:, 0],
            "mu": mu, "caps": 2 if k_g > 0 else 1}


def drive(ck):
    """Torque budget of one checkpoint (torques about the axis, signed with the rotation)."""
    g = float(ck["par"]["gravity"])
    sign = 1.0 if ck["omega"] >= 0 else -1.0
    m = 1.0 / ck["inv_mass"]
    x, y = ck["x"], ck["y"]
    weight = float(m.sum() * g)
    xc, yc = float((m * x).sum() / m.sum()), float((m * y).sum() / m.sum())
    w = wall_contacts(ck)
    # All contact forces and torques about the axis: pairs cancel, caps push along z.
    t_wall = sign * float((x * ck["fy"] - y * ck["fx"]).sum() + ck["tz"].sum())
    lever = float((np.abs(w["fn"]) * w["r_c"]).sum())  # sum over wall contacts of |f_n| r_c
    f_ck = np.array([ck["fx"].sum(), ck["fy"].sum()])
    # Largest azimuth phi of the centre of mass the small grains' cap could hold: all wall contacts at
    # n mu_ss^w |f_n| against the gravity torque M g r_cm sin(phi).
    mu_cap_small = w["caps"] * float(w["mu"][0])
    hold = mu_cap_small * lever / (weight * math.hypot(xc, yc))
    par = ck["par"]
    ratio = lambda a, b: a / b if b != 0 else float("nan")  # noqa: E731  (a bed at rest: T = 0)
    out = {"revs": ck["revs"],
           "k_g": float(par["forces.k_g"]), "k_g_wall": float(par["forces.k_g_wall"]),
           "k_n": float(par["forces.k_n"]),
           "phi": math.degrees(math.atan2(sign * xc, -yc)),
           "phi_small_cap": math.degrees(math.asin(min(1.0, hold))),
           "t_gravity_ratio": ratio(t_wall, sign * float((m * g * x).sum())),
           "t_rebuilt_ratio": ratio(sign * float(w["torque"].sum()), t_wall),
           "force_check": float(np.abs(w["force"][:, :2].sum(0) - f_ck).max() / weight),
           "mu_drive": ratio(t_wall, lever),
           "mu_cap_small": mu_cap_small,
           "mu_cap": ratio(w["caps"] * float((w["mu"][w["species"]] * np.abs(w["fn"]) * w["r_c"]).sum()),
                           lever)}
    for s, name in ((0, "small"), (1, "big")):
        sel = w["species"] == s
        out[f"at_cap_{name}"] = float((w["fs"][sel] >= AT_CAP * w["cap"][sel]).mean()) \
            if sel.any() and w["cap"][sel].max() > 0 else float("nan")
        out[f"drive_share_{name}"] = ratio(sign * float(w["torque"][sel].sum()), t_wall)
    return out


def drive_budget(run_dir):
    """drive() averaged over the run's kept checkpoints (revs: the newest); None without any."""
    rows = [drive(read_checkpoint(p)) for p in checkpoint_files(run_dir)]
    rows = [r for r in rows if r["revs"] > 0]
    if not rows:
        return None
    out = {k: float(np.mean([r[k] for r in rows])) for k in rows[0]}
    out["revs"] = rows[-1]["revs"]
    out["checkpoints"] = len(rows)
    return out


COLUMNS = (("phi", "{:.1f}"), ("phi_small_cap", "{:.1f}"), ("mu_drive", "{:.3f}"),
           ("mu_cap_small", "{:.2f}"),
           ("mu_cap", "{:.3f}"), ("at_cap_small", "{:.2f}"), ("at_cap_big", "{:.2f}"),
           ("drive_share_big", "{:.2f}"), ("t_gravity_ratio", "{:.3f}"),
           ("t_rebuilt_ratio", "{:.3f}"), ("force_check", "{:.1e}"))


SECTION_INTRO = """## What turns the bed: the wall's torque budget

Only the curved wall's tangential forces turn the bed about the drum axis: pair forces cancel in
pairs, the wall's normal forces are radial and the smooth end caps push along z. In a steady
state that torque T_wall balances gravity's, T_gravity = Σ m g x, and so sets φ, the azimuth
of the bed's centre of mass measured from straight below the axis towards the rising side (not
the free surface's angle). `validation/wall_drive.py` reads T_wall from the
per-grain forces and torques of each run's kept checkpoints (averaged over them) and rebuilds
every wall contact from positions, velocities, spins and wall slips with the engine's contact
law, to split the drive by species and find the contacts that slide at their cap μ|f_n|.
μ_drive = T_wall / Σ|f_n| r_c (over the wall contacts, r_c the contact radius) is the ratio of
the wall's tangential to normal load, weighted by the contact radius: the friction the wall
effectively transmits. It is bounded by the cap over all contacts, each contact's own n μ^w
weighted by |f_n| r_c, with n = 2 where the wall has a spring (f_s and f_g are capped
separately, Eqs. 3 and 5) and 1 without; the small grains' cap n μ_ss^w is shown beside it
because most wall contacts are small grains. "φ at the small grains' cap" is the azimuth a wall
with every contact at n μ_ss^w could hold, sin φ = n μ_ss^w Σ|f_n| r_c / (M g r_cm) (90: no
limit); beds exceed it where big grains, with their larger μ^w, carry much of the drive.
Checks in the last three columns: T_wall / T_gravity near 1 (steady state); the rebuilt wall
torque over the checkpoint's; the largest difference between the rebuilt total wall force and
the checkpoint's (all contact forces summed, pairs cancelling), over the bed's weight: the
stored velocities are a half step from those the forces saw, nothing else differs.
"""


def report_section(rows, sliding, plot_path=None, rel=str):
    """Markdown lines for the validation report. rows: dicts with id, drive (drive_budget)
    and bed_turn (wall-layer speed over the wall's); sliding: the bed_turn below which a bed
    counts as sliding."""
    rows = [r for r in rows if r.get("drive")]
    if not rows:
        return []
    L = [SECTION_INTRO]
    L.append("| run | k_g / k_g at the wall | revolutions | φ (°) | φ at the small grains' "
             "cap (°) | μ_drive | cap: small grains / all contacts | wall contacts at the "
             "cap: small / big | big grains' share of T_wall | wall-layer speed / wall's "
             "| T_wall / T_gravity | rebuilt / checkpoint T_wall | wall force check |")
    L.append("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        b = r["drive"]
        turn = r.get("bed_turn", float("nan"))
        L.append(f"| {r['id']} | {b['k_g']:g} / {b['k_g_wall']:g} | {b['revs']:.1f} "
                 f"({b['checkpoints']} checkpoint{'s' if b['checkpoints'] != 1 else ''}) "
                 f"| {b['phi']:.1f} | {b['phi_small_cap']:.1f} "
                 f"| {b['mu_drive']:.3f} | {b['mu_cap_small']:.2f} / {b['mu_cap']:.3f} "
                 f"| {b['at_cap_small']:.2f} / {b['at_cap_big']:.2f} | {b['drive_share_big']:.2f} "
                 f"| {turn:.2f} | {b['t_gravity_ratio']:.3f} | {b['t_rebuilt_ratio']:.4f} "
                 f"| {b['force_check']:.1e} |")
    L.append("")
    slid = [r for r in rows if r.get("bed_turn", 1.0) < sliding]
    if slid:
        L.append("Beds sliding on the wall (wall-layer speed below {:g} of the wall's): {}.\n".format(
            sliding, "; ".join(f"{r['id']}: φ {r['drive']['phi']:.1f}° (at the small grains' cap "
                               f"{r['drive']['phi_small_cap']:.1f}°), μ_drive "
                               f"{r['drive']['mu_drive']:.3f} against a small-grain cap of "
                               f"{r['drive']['mu_cap_small']:.2f}" for r in slid)))
    if plot_path:
        L.append("![the centre of mass's azimuth against the friction the wall transmits]"
                 f"({rel(plot_path)})\n")
    return L


def phi_plot(plt, rows, sliding, path):
    """The centre of mass's azimuth phi against mu_drive, one point per run
    (plt: matplotlib.pyplot, or None)."""
    rows = [r for r in rows if r.get("drive")]
    if plt is None or not rows:
        return None
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    for r in rows:
        b = r["drive"]
        slides = r.get("bed_turn", 1.0) < sliding
        no_spring = b["k_g"] < NO_SPRING * float(b["k_n"])
        colour = "tab:red" if slides else ("tab:orange" if no_spring else "tab:blue")
        ax.plot(b["mu_drive"], b["phi"], "o", color=colour)
        ax.annotate(r["id"], (b["mu_drive"], b["phi"]), textcoords="offset points", xytext=(4, 3),
                    fontsize=7)
    for mu in sorted({r["drive"]["mu_cap_small"] for r in rows if r["drive"]["mu_cap_small"] < 0.4}):
        ax.axvline(mu, color="grey", lw=0.8, ls="--")
    ax.set_xlabel("μ_drive = T_wall / Σ|f_n| r_c (dashed: small grains' caps n μ_ss)")
    ax.set_ylabel("φ: azimuth of the bed's centre of mass (degrees)")
    ax.set_title("What the wall transmits and where the bed's centre of mass sits\n"
                 "red: bed slides on the wall; orange: no spring between grains, carried; blue: k_g > 0",
                 fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run_dirs", nargs="+", help="run directories (each with checkpoints/)")
    args = ap.parse_args(argv)
    print("| run | revs | " + " | ".join(k for k, _ in COLUMNS) + " |")
    print("|---|---|" + "---|" * len(COLUMNS))
    for d in args.run_dirs:
        b = drive_budget(d)
        if b is None:
            print(f"| {os.path.basename(os.path.normpath(d))} | no checkpoints |")
            continue
        print(f"| {os.path.basename(os.path.normpath(d))} | {b['revs']:.1f} | "
              + " | ".join(f.format(b[k]) for k, f in COLUMNS) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
