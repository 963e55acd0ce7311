#!/usr/bin/python3
"""Checks grancyl's HDF5 files the way other programs see them.

usage: check_files.py MAKE_SAMPLES OUTDIR

Runs MAKE_SAMPLES to write files of known content (see sample_data.hpp), then checks the
H5MD layout with h5py, reads the trajectory with MDAnalysis, opens the XDMF sidecar with the
XDMF library (the one behind ParaView's Xdmf3 reader), and reads a time series with h5py in
SWMR mode while a writer still holds it. Exits 77 (skipped) when h5py or numpy is missing;
MDAnalysis and xdmf checks are skipped one by one when absent.
"""
import os
import subprocess
import sys

try:
    import h5py
    import numpy as np
except ImportError as e:  # pragma: no cover
    print(f"SKIP: {e}")
    sys.exit(77)

failures = []
skipped = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print(f"FAIL: {what}")


def expected(n, f):
    r = np.arange(n, dtype=np.float64)
    pos = np.stack([0.01 * r + f, -0.02 * r, 0.1 * r + 0.5 * f], axis=1).astype(np.float32)
    vel = np.stack([r, np.full(n, f), np.full(n, -1.0)], axis=1).astype(np.float32)
    return pos, vel


def check_h5md_layout(path, n, frames):
    with h5py.File(path, "r") as f:
        check(list(f["h5md"].attrs["version"]) == [1, 1], "h5md version [1, 1]")
        check(f["h5md/author"].attrs["name"] == b"make_samples", "author name")
        check(f["h5md/creator"].attrs["name"] == b"grancyl", "creator name")
        check("version" in f["h5md/creator"].attrs, "creator version")
        box = f["particles/all/box"]
        check(box.attrs["dimension"] == 3, "box dimension 3")
        check([s.decode() for s in box.attrs["boundary"]] == ["none", "none", "none"],
              "box boundary")
        edges = box["edges/value"]
        check(edges.shape == (frames, 3, 3), f"edges shape {edges.shape}")
        check(np.array_equal(edges[0], np.diag([14.0, 14.0, 12.0])), "edges diag(D, D, L)")
        pos_el = f["particles/all/position"]
        check(pos_el["step"].dtype == np.int64 and pos_el["step"].maxshape == (None,),
              "step int64, extendible")
        check(pos_el["time"].dtype == np.float64 and pos_el["time"].maxshape == (None,),
              "time float64, extendible")
        check(list(pos_el["step"][:]) == [100 * (k + 1) for k in range(frames)], "steps")
        check(np.allclose(pos_el["time"][:], [0.5 * (k + 1) for k in range(frames)]), "times")
        value = pos_el["value"]
        check(value.shape == (frames, n, 3) and value.maxshape == (None, n, 3),
              f"position value shape {value.shape} max {value.maxshape}")
        check(value.dtype == np.float32, "position float32")
        check(value.chunks is not None and value.compression == "gzip", "chunked, deflate")
        for k in range(frames):
            pos, vel = expected(n, k)
            check(np.array_equal(value[k], pos), f"positions of frame {k}")
            check(np.array_equal(f["particles/all/velocity/value"][k], vel),
                  f"velocities of frame {k}")
        check(np.array_equal(f["particles/all/id/value"][0], np.arange(n)), "ids")
        check(np.array_equal(f["particles/all/species/value"][1], np.arange(n) % 2), "species")
        d = f["particles/all/diameter/value"]
        check(d.shape == (frames, n) and np.allclose(d[2], 1 + 0.001 * np.arange(n)),
              "diameters")
        # Shared sampling: every element's step is the position's dataset (hard links).
        for el in ("velocity", "species", "diameter", "id", "box/edges"):
            check(f[f"particles/all/{el}/step"].id == pos_el["step"].id or
                  h5py.h5o.get_info(f[f"particles/all/{el}/step"].id).addr ==
                  h5py.h5o.get_info(pos_el["step"].id).addr, f"{el}/step linked")
        check(np.allclose(f["observables/revolutions/value"][:],
                          [0.25 * (k + 1) for k in range(frames)]), "observables/revolutions")
        check(f["parameters"].attrs["size_ratio"] == 2.0, "parameters size_ratio")
        # The sidecar's per-frame views show the same data as the H5MD elements.
        for k in range(frames):
            check(np.array_equal(f[f"xdmf/position/{k}"][:], value[k]), f"view position {k}")
            check(np.array_equal(f[f"xdmf/species/{k}"][:],
                                 f["particles/all/species/value"][k]), f"view species {k}")
        check(np.array_equal(f["xdmf/connectivity"][:], np.arange(n)), "connectivity")


def check_mdanalysis(path, n, frames):
    try:
        import warnings
        warnings.simplefilter("ignore")
        import MDAnalysis as mda
    except ImportError:
        skipped.append("MDAnalysis")
        return
    # Reduced MD units have no MDAnalysis name, so unit conversion is off.
    u = mda.Universe.empty(n, trajectory=True)
    u.load_new(path, format="H5MD", convert_units=False)
    check(u.trajectory.n_frames == frames, f"MDAnalysis frames {u.trajectory.n_frames}")
    for ts in u.trajectory:
        pos, vel = expected(n, ts.frame)
        check(np.array_equal(ts.positions, pos), f"MDAnalysis positions frame {ts.frame}")
        check(np.array_equal(ts.velocities, vel), f"MDAnalysis velocities frame {ts.frame}")
        check(abs(ts.time - 0.5 * (ts.frame + 1)) < 1e-12, "MDAnalysis time")
        check(ts.dimensions is not None and
              np.allclose(ts.dimensions, [14, 14, 12, 90, 90, 90]), "MDAnalysis box")
        check(ts.data["step"] == 100 * (ts.frame + 1), "MDAnalysis step")
    # The H5MD reader directly, as format detection by extension does it.
    from MDAnalysis.coordinates.H5MD import H5MDReader
    r = H5MDReader(path, convert_units=False)
    check(r.n_atoms == n and r.n_frames == frames, "H5MDReader sizes")
    r.close()
    print(f"MDAnalysis {mda.__version__}: {frames} frames of {n} particles read")


def check_xdmf_items(h5_path):
    """Every HDF item of the sidecar names a dataset of the shape and type it declares (what a
    strict XDMF reader relies on), parsed with the standard library alone."""
    import xml.etree.ElementTree as ET
    kinds = {("Float", "4"): "f4", ("Float", "8"): "f8", ("Int", "4"): "i4",
             ("UChar", "1"): "u1", ("Char", "1"): "i1"}
    items = ET.parse(h5_path + ".xmf").getroot().iter("DataItem")
    count = 0
    with h5py.File(h5_path, "r") as f:
        for item in items:
            if item.get("Format") != "HDF":
                continue
            count += 1
            name, _, dset = item.text.strip().rpartition(":")
            check(name == os.path.basename(h5_path), f"xdmf item file {name}")
            dims = tuple(int(d) for d in item.get("Dimensions").split())
            check(dset in f, f"xdmf item {dset} exists")
            if dset not in f:
                continue
            check(f[dset].shape == dims, f"xdmf item {dset}: declared {dims}, stored {f[dset].shape}")
            want = kinds.get((item.get("NumberType", "Float"), item.get("Precision", "4")))
            check(want is not None and f[dset].dtype.str[1:] in (want, want.replace("i", "u")),
                  f"xdmf item {dset}: declared {want}, stored {f[dset].dtype}")
    check(count > 0, "xdmf items")


def check_xdmf(h5_path, n, frames):
    try:
        import xdmf.Xdmf as X  # Debian python3-xdmf
    except ImportError:
        try:
            import Xdmf as X
        except ImportError:
            skipped.append("xdmf")
            return
    dom = X.XdmfReader.New().read(h5_path + ".xmf")
    coll = dom.getGridCollection(0)
    check(coll.getNumberUnstructuredGrids() == frames, "xdmf: one grid per frame")
    for k in range(frames):
        g = coll.getUnstructuredGrid(k)
        check(abs(g.getTime().getValue() - 0.5 * (k + 1)) < 1e-12, f"xdmf time {k}")
        geo = g.getGeometry()
        geo.read()
        check(geo.getNumberPoints() == n, f"xdmf points {geo.getNumberPoints()}")
        xyz = np.array([geo.getValueAsFloat64(i) for i in range(3 * n)]).reshape(n, 3)
        pos, _ = expected(n, k)
        check(np.array_equal(xyz.astype(np.float32), pos), f"xdmf positions frame {k}")
        names = {g.getAttribute(i).getName() for i in range(g.getNumberAttributes())}
        check({"velocity", "species", "diameter", "id"} <= names, f"xdmf attributes {names}")
        sp = g.getAttribute("species")
        sp.read()
        check([sp.getValueAsInt32(i) for i in range(n)] == [i % 2 for i in range(n)],
              "xdmf species")
        topo = g.getTopology()
        check(topo.getType().getName() == "Polyvertex", "xdmf topology")
    print(f"XDMF: {frames} grids of {n} points read")


def check_timeseries(path, rows):
    with h5py.File(path, "r", libver="latest", swmr=True) as f:
        check(f["timeseries/step"].shape == (rows,), "timeseries rows")
        check(list(f["timeseries/step"][:]) == [1000 * (k + 1) for k in range(rows)],
              "timeseries steps")
        check(f["profiles/axial"].shape == (rows, 5), "axial profile shape")
        check(f["profiles/radial"].shape == (rows, 4), "radial profile shape")
        check(f["profiles/radial"][0, 1] == -1.0, "radial padding")


def check_live_timeseries(make_samples, outdir):
    """A writer holds the file open; h5py in SWMR mode sees its rows as they are flushed."""
    p = subprocess.Popen([make_samples, "--hold", outdir], stdin=subprocess.PIPE,
                         stdout=subprocess.PIPE, text=True)
    path = os.path.join(outdir, "ts-live.h5")
    try:
        check(p.stdout.readline().strip() == "ready 3", "live writer ready")
        with h5py.File(path, "r", libver="latest", swmr=True) as f:
            step = f["timeseries/step"]
            check(step.shape == (3,), f"live: 3 rows seen, got {step.shape}")
            p.stdin.write("go\n")
            p.stdin.flush()
            check(p.stdout.readline().strip() == "ready 5", "live writer second batch")
            step.refresh()
            check(step.shape == (5,), f"live: 5 rows after refresh, got {step.shape}")
            check(step[4] == 5000, "live: last step")
        p.stdin.write("go\n")
        p.stdin.flush()
    finally:
        p.stdin.close()
        check(p.wait(timeout=60) == 0, "live writer exit status")
    print("SWMR: h5py followed a live time series")


def main():
    make_samples, outdir = sys.argv[1], sys.argv[2]
    os.makedirs(outdir, exist_ok=True)
    subprocess.run([make_samples, outdir], check=True)
    snap = os.path.join(outdir, "snap.h5md")
    check_h5md_layout(snap, 50, 4)
    with h5py.File(os.path.join(outdir, "periodic.h5md"), "r") as f:
        check([s.decode() for s in f["particles/all/box"].attrs["boundary"]] ==
              ["none", "none", "periodic"], "periodic boundary")
    with h5py.File(os.path.join(outdir, "subset.h5md"), "r") as f:
        ids = f["particles/all/id/value"][0]
        check(0 < len(ids) < 50 and np.all(np.diff(ids) > 0), "subset ids ascending")
        check("velocity" not in f["particles/all"], "subset without velocities")
        check(np.array_equal(f["particles/all/position/value"][1][:, 1],
                             (-0.02 * ids).astype(np.float32)), "subset rows follow ids")
    check_mdanalysis(snap, 50, 4)
    check_xdmf_items(snap)
    check_xdmf(snap, 50, 4)
    # The same file after a salvage and a resume (as after a crash).
    salvaged = os.path.join(outdir, "salvaged.h5md")
    check_h5md_layout(salvaged, 50, 4)
    check_mdanalysis(salvaged, 50, 4)
    check_xdmf_items(salvaged)
    check_xdmf(salvaged, 50, 4)
    check_timeseries(os.path.join(outdir, "ts.h5"), 3)
    check_live_timeseries(make_samples, outdir)
    if skipped:
        print("skipped (module missing): " + ", ".join(skipped))
    if failures:
        print(f"{len(failures)} failed")
        return 1
    print("all checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
