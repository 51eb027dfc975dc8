#!/usr/bin/env python3
"""Independent oracle for the re-analysis of other codes' runs (issue 15).

Computes, with numpy only and straight from the raw files of every shared reference run
(../shared/reference/{yade,liggghts,lammps}), the sample volume and height and the Love-Weber
sums of each frame, then runs `triaxkit analyze` on the same run and checks that its table
agrees (relative 1e-9 on V, H and the stress tensors). Nothing here uses triaxkit code.

  particle-centred Love-Weber stress (tension positive, N m / m3):
      S_lw = [ sum_pairs f_i (x) (x_j - x_i) + sum_wall-contacts f (x) (c - x_grain) ] / V
  triaxkit's sigma_lw_ij = -S_lw (compression positive), in its frame (sample axis z).

usage: reanalysis_oracle.py TRIAXKIT SHARED_DIR WORK_DIR
exit 0 = agreement, 1 = disagreement, 77 = skipped (no numpy or no shared reference data).
"""
import glob
import gzip
import json
import math
import os
import subprocess
import sys
import warnings

try:
    import numpy as np
except ImportError:
    print("SKIP: python3 numpy is not installed")
    sys.exit(77)

warnings.filterwarnings("ignore", message="loadtxt: input contained no data")
TOL = 1e-9
failures = []
checks = []


def rel(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


def check(what, err, tol=TOL):
    checks.append((what, err))
    ok = err <= tol
    print("%-78s %.3g %s" % (what, err, "ok" if ok else "FAIL (tol %g)" % tol))
    if not ok:
        failures.append(what)


# ---------------------------------------------------------------- triaxkit's table
def analyze(triaxkit, args, out):
    cmd = [triaxkit, "analyze"] + args + ["-o", out, "--no-store"]
    r = subprocess.run(cmd, capture_output=True, text=True)
    return r


def read_table(path):
    with open(path) as f:
        header = f.readline().rstrip("\n").split(",")
        names = [h[: h.rfind(" [")] for h in header]
        rows = [line.rstrip("\n").split(",") for line in f if line.strip()]
    return {n: np.array([float(r[k]) if r[k] else np.nan for r in rows]) for k, n in enumerate(names)}, header


COMP9 = ["xx", "xy", "xz", "yx", "yy", "yz", "zx", "zy", "zz"]


def table_tensor(t, prefix, row):
    return np.array([t[prefix + c][row] for c in COMP9]).reshape(3, 3)


def run_triaxkit(triaxkit, args, out, label):
    r = analyze(triaxkit, args, out)
    if r.returncode != 0:
        failures.append(label + ": triaxkit analyze exit %d: %s" % (r.returncode, r.stderr.strip()[-400:]))
        print("FAIL", failures[-1])
        return None, None, r
    t, header = read_table(out)
    return t, header, r


# ---------------------------------------------------------------- YADE
def load_gz_csv(path):
    with gzip.open(path, "rt") as f:
        hdr = f.readline().strip().split(",")
        a = np.loadtxt(f, delimiter=",", ndmin=2)
    if a.size == 0:
        a = np.zeros((0, len(hdr)))
    return {h: a[:, k] for k, h in enumerate(hdr)}


def v3(t, p):
    return np.stack([t[p + "x"], t[p + "y"], t[p + "z"]], axis=1)


Y_TO_Z = [2, 0, 1]  # triaxkit (x,y,z) = YADE (z,x,y) when YADE's axis is y


def yade_frame(d, tag):
    J = json.load(open(os.path.join(d, tag + "_yade.json")))
    C = load_gz_csv(os.path.join(d, tag + "_contacts.csv.gz"))
    W = load_gz_csv(os.path.join(d, tag + "_wallcontacts.csv.gz"))
    F = v3(C, "fn") + v3(C, "fs")  # on id2; on id1: -F, branch x2 - x1 = b
    S = np.einsum("ni,nj->ij", -F, v3(C, "b"))
    applied = W["isDuplicate"] != 1  # YADE does not apply the duplicates
    S += np.einsum("ni,nj->ij", v3(W, "f_on_sphere_")[applied], v3(W, "rc")[applied])
    if J.get("periodic"):
        V = J["cell_volume"]
        H = J["cell_hSize"][1][1]
    elif os.path.exists(os.path.join(d, tag + "_membrane_nodes.csv.gz")):
        N = load_gz_csv(os.path.join(d, tag + "_membrane_nodes.csv.gz"))
        P = load_gz_csv(os.path.join(d, tag + "_membrane_pfacets.csv.gz"))
        row = {int(i): k for k, i in enumerate(N["id"])}
        X = v3(N, "")
        tri = np.array([[row[int(a)], row[int(b)], row[int(c)]] for a, b, c in zip(P["node1"], P["node2"], P["node3"])])
        a, b, c = X[tri[:, 0]], X[tri[:, 1]], X[tri[:, 2]]
        Av = 0.5 * np.cross(b - a, c - a)
        vol = np.sum(np.einsum("ni,ni->n", (a + b + c) / 3, Av)) / 3  # lateral part (divergence theorem)
        for ring, sign in ((0, -1), (int(N["ring"].max()), 1)):  # flat caps at the end rows
            R = X[N["ring"] == ring]
            ang = np.arctan2(R[:, 1], R[:, 0])
            R = R[np.argsort(ang)]
            A = 0.5 * abs(np.sum(R[:, 0] * np.roll(R[:, 1], -1) - np.roll(R[:, 0], -1) * R[:, 1]))
            vol += sign * R[:, 2].mean() * A / 3
        rn = J["membrane"]["membrane_node_radius"]
        V = vol - rn * np.sum(np.linalg.norm(Av, axis=1))  # inner surface: node radius inside the centres
        WL = load_gz_csv(os.path.join(d, tag + "_walls.csv.gz"))
        z = {int(i): (WL["z"][k], WL["hz"][k]) for k, i in enumerate(WL["id"])}
        bot, top = J["platen_ids"]["bottom"], J["platen_ids"]["top"]
        H = (z[top][0] - z[top][1]) - (z[bot][0] + z[bot][1])
    else:
        WL = load_gz_csv(os.path.join(d, tag + "_walls.csv.gz"))
        c, h = v3(WL, ""), v3(WL, "h")
        lo, hi = [], []
        for ax in range(3):  # the two walls thin along ax
            k = np.nonzero(np.argmin(h, axis=1) == ax)[0]
            k = k[np.argsort(c[k, ax])]
            lo.append(c[k[0], ax] + h[k[0], ax])
            hi.append(c[k[1], ax] - h[k[1], ax])
        V = float(np.prod(np.array(hi) - np.array(lo)))
        H = hi[1] - lo[1]
    return J, V, H, S / V


def pfacet_split_residual(d, tag, V):
    """Why Eq. 5/6 of the YADE membrane leave ~1e-4 p: the moment of the contact forces as YADE
    handed them to the nodes (each node's share = O.forces.f - pressure - links) minus their moment
    at the contact points projected onto the PFacets' node planes (triaxkit's transfer point),
    over V: compression positive, max |component| [Pa]."""
    N = load_gz_csv(os.path.join(d, tag + "_membrane_nodes.csv.gz"))
    L = load_gz_csv(os.path.join(d, tag + "_membrane_links.csv.gz"))
    P = load_gz_csv(os.path.join(d, tag + "_membrane_pfacets.csv.gz"))
    W = load_gz_csv(os.path.join(d, tag + "_wallcontacts.csv.gz"))
    row = {int(i): k for k, i in enumerate(N["id"])}
    X = v3(N, "")
    share = np.stack([N["fx_total"], N["fy_total"], N["fz_total"]], 1) - np.stack(
        [N["fx_pressure"], N["fy_pressure"], N["fz_pressure"]], 1)
    F = v3(L, "fn") + v3(L, "fs")  # link force on id2
    for k in range(len(L["id1"])):
        share[row[int(L["id2"][k])]] -= F[k]
        share[row[int(L["id1"][k])]] += F[k]
    pf = {int(i): (row[int(a)], row[int(b)], row[int(c)]) for i, a, b, c in zip(P["pfacet_id"], P["node1"], P["node2"], P["node3"])}
    M = np.zeros((3, 3))
    for k in np.nonzero(W["isDuplicate"] != 1)[0]:
        t = pf.get(int(W["wall_id"][k]))
        if t is None:
            continue  # a platen
        a, b, c = X[t[0]], X[t[1]], X[t[2]]
        n = np.cross(b - a, c - a)
        n /= np.linalg.norm(n)
        x = v3(W, "cp")[k] - n.dot(v3(W, "cp")[k] - a) * n
        M += np.outer(-v3(W, "f_on_sphere_")[k], x)
    return float(np.max(np.abs(np.einsum("ni,nj->ij", share, X) - M)) / V)


def yade_case(triaxkit, ref, work, case):
    d = os.path.join(ref, "yade", "data", case)
    if not os.path.isdir(d):
        return
    tags = sorted(os.path.basename(p)[: -len("_yade.json")] for p in glob.glob(os.path.join(d, "*_yade.json")))
    frames = sorted((yade_frame(d, tg) + (tg,) for tg in tags), key=lambda f: f[0]["iter"])
    report = {r["tag"]: r for r in json.load(open(os.path.join(d, "check_report.json")))}
    t, _, _ = run_triaxkit(triaxkit, [d], os.path.join(work, case + ".csv"), case)
    rotate = case.startswith("walls") or case.startswith("periodic")
    for k, (J, V, H, S, tag) in enumerate(frames):
        # the oracle against YADE's own numbers (check_report.json of the reference)
        check("%s %s: oracle V vs check_report V" % (case, tag), rel(V, report[tag]["V"]), 1e-12)
        check("%s %s: oracle LW vs check_report sigma_LW_particle_centred" % (case, tag),
              rel(S, report[tag]["sigma_LW_particle_centred"]), 1e-12)
        if t is None:
            continue
        ours = S[np.ix_(Y_TO_Z, Y_TO_Z)] if rotate else S
        check("%s %s: triaxkit volume vs oracle" % (case, tag), rel(t["volume"][k], V))
        check("%s %s: triaxkit height vs oracle" % (case, tag), rel(t["height"][k], H))
        check("%s %s: triaxkit sigma_lw vs oracle" % (case, tag), rel(-table_tensor(t, "sigma_lw_", k), ours))
        if case.startswith("membrane"):
            split = pfacet_split_residual(d, tag, V)
            print("   %s %s: Eq. 6 residual %.4g Pa; YADE's node split vs the projected points %.4g Pa" %
                  (case, tag, t["eq6_res_norm"][k], split))
            check("%s %s: triaxkit Eq. 6 residual = YADE's non-projected node split" % (case, tag),
                  rel(t["eq6_res_norm"][k], split), 1e-6)
        check("%s %s: triaxkit sigma_lw vs check_report" % (case, tag),
              rel(-table_tensor(t, "sigma_lw_", k), np.array(report[tag]["sigma_LW_particle_centred"])[np.ix_(Y_TO_Z, Y_TO_Z)]
                  if rotate else report[tag]["sigma_LW_particle_centred"]))


# ---------------------------------------------------------------- LAMMPS / LIGGGHTS dumps
def dump_frames(path):
    """Frames of a LAMMPS-style text dump: (step, box (3x2), column names, rows as float array)."""
    out = []
    with open(path) as f:
        lines = f.read().split("\n")
    i = 0
    while i < len(lines):
        if lines[i].startswith("ITEM: TIMESTEP"):
            step = int(lines[i + 1])
            n = int(lines[i + 3])
            box = np.array([[float(v) for v in lines[i + 5 + a].split()[:2]] for a in range(3)])
            cols = lines[i + 8].split()[2:]
            rows = np.array([[float(v) for v in lines[i + 9 + r].split()] for r in range(n)]).reshape(n, len(cols))
            out.append((step, box, cols, rows))
            i += 9 + n
        else:
            i += 1
    return out


def lig_oracle(ref):
    dd = os.path.join(ref, "liggghts", "dumps")
    atoms, pairs, walls = (dump_frames(os.path.join(dd, n)) for n in ("atoms.liggghts", "pairs.local", "walls.local"))
    ztop = {int(r[0]): r[1] for r in np.loadtxt(os.path.join(dd, "walls.txt"), ndmin=2)}
    # The membrane mesh: a 24-gon cylinder; its section = the polygon of the vertices at z = 0.
    verts = []
    for line in open(os.path.join(ref, "liggghts", "meshes", "membrane.stl")):
        w = line.split()
        if w and w[0] == "vertex":
            verts.append([float(v) for v in w[1:]])
    verts = np.unique(np.round(np.array(verts), 12), axis=0)
    ring = verts[np.abs(verts[:, 2]) < 1e-12]
    ring = ring[np.argsort(np.arctan2(ring[:, 1], ring[:, 0]))]
    a_poly = 0.5 * abs(np.sum(ring[:, 0] * np.roll(ring[:, 1], -1) - np.roll(ring[:, 0], -1) * ring[:, 1]))
    out = []
    for (step, _, ac, A), (_, _, _, Pp), (_, _, _, Wr) in zip(atoms, pairs, walls):
        c = {n: k for k, n in enumerate(ac)}
        x = {int(r[c["id"]]): r[[c["x"], c["y"], c["z"]]] for r in A}
        I3 = np.einsum("ni,nj->ij", Pp[:, 9:12], Pp[:, 3:6] - Pp[:, 0:3])  # force on i (x) (x_j - x_i)
        xg = np.array([x[int(i)] for i in Wr[:, 8]])
        S = I3 + np.einsum("ni,nj->ij", Wr[:, 9:12], Wr[:, 0:3] - xg)  # + wall force on the grain (x) (wall point - centre)
        Sn = I3 + np.einsum("ni,nj->ij", Wr[:, 12:15], Wr[:, 0:3] - xg)  # the normal part of the wall forces only
        Fp = A[:, [c["fx"], c["fy"], c["fz"]]]
        Xp = A[:, [c["x"], c["y"], c["z"]]]
        R = np.einsum("ni,nj->ij", Fp, Xp)
        # platen planes from the wall points of each platen's contacts (mesh 0 bottom, 2 top)
        zb = Wr[Wr[:, 6] == 0, 2].mean()
        zt = Wr[Wr[:, 6] == 2, 2].mean()
        out.append(dict(step=step, S=S, Sn=Sn, I3=I3, R=R, zb_points=zb, zt_points=zt, zt_file=ztop[step], a_poly=a_poly))
    return out


def lig_case(triaxkit, ref, work):
    dd = os.path.join(ref, "liggghts", "dumps")
    if not os.path.isdir(dd):
        return
    base = [os.path.join(dd, "atoms.liggghts"), "--pairs", os.path.join(dd, "pairs.local"), "--walls",
            os.path.join(dd, "walls.local")]
    frames = lig_oracle(ref)
    R = 0.0055
    # Without geometry: exit 2 naming the options.
    r = analyze(triaxkit, base, os.path.join(work, "lig_none.csv"))
    named = all(o in r.stderr for o in ("--radius", "--diameter", "--volume", "--mesh", "--volume-from hull"))
    check("liggghts: no geometry option -> exit 2 naming the options (0 = yes)",
          0.0 if r.returncode == 2 and named and r.stderr.count("\n") == 1 else 1.0, 0.0)
    cases = [
        ("--radius, platens from the wall points", ["--radius", "5.5mm"], lambda f: math.pi * R * R * (f["zt_points"] - f["zb_points"]),
         lambda f: f["zt_points"] - f["zb_points"]),
        ("--radius --platens walls.txt", ["--radius", "5.5mm", "--platens", os.path.join(dd, "walls.txt")],
         lambda f: math.pi * R * R * (f["zt_file"] - f["zb_points"]), lambda f: f["zt_file"] - f["zb_points"]),
        ("--mesh membrane.stl --platens walls.txt", ["--mesh", os.path.join(ref, "liggghts", "meshes", "membrane.stl"),
                                                     "--platens", os.path.join(dd, "walls.txt")],
         lambda f: f["a_poly"] * (f["zt_file"] - f["zb_points"]), lambda f: f["zt_file"] - f["zb_points"]),
        ("--mesh mesh_*.vtk (LIGGGHTS dump mesh/vtk)", ["--mesh"] + sorted(glob.glob(os.path.join(dd, "mesh_*.vtk"))),
         lambda f: f["a_poly"] * (f["zt_points"] - f["zb_points"]), lambda f: f["zt_points"] - f["zb_points"]),
    ]
    cases.append(("--radius --wall-normal-only", ["--radius", "5.5mm", "--wall-normal-only"], cases[0][2], cases[0][3]))
    for label, opts, vol, height in cases:
        out = os.path.join(work, "lig_%d.csv" % len(checks))
        t, header, _ = run_triaxkit(triaxkit, base + opts + ["--confining-pressure", "60kPa"], out, "liggghts " + label)
        if t is None:
            continue
        for k, f in enumerate(frames):
            V = vol(f)
            tol = 1e-9 if "vtk" not in label else 2e-6  # the VTK dump prints the top platen with 6 digits
            check("liggghts %s step %d: V" % (label, f["step"]), rel(t["volume"][k], V), tol)
            check("liggghts %s step %d: H" % (label, f["step"]), rel(t["height"][k], height(f)), tol)
            S = f["Sn"] if "normal-only" in label else f["S"]
            check("liggghts %s step %d: sigma_lw" % (label, f["step"]), rel(-table_tensor(t, "sigma_lw_", k), S / V), tol)
            # Eq. 3 with the resultant term: sigma_int = -(I_3 + sum_p F_p (x) x_p)/V, symmetrised
            sint = np.array([[t["sigma_int_" + (a + b if a <= b else b + a)][k] for b in "xyz"] for a in "xyz"])
            I = (f["I3"] + f["R"]) / V
            check("liggghts %s step %d: sigma_int" % (label, f["step"]), rel(-sint, 0.5 * (I + I.T)), tol)
            check("liggghts %s step %d: p column = 60 kPa" % (label, f["step"]), rel(t["confining_pressure"][k], 60e3), 0.0)
        # no p-dependent column silently zero: q_meas, phi_meas present and not 0 / 90 deg
        bad = [n for n in ("sigma_rad_meas", "q_meas", "p_meas", "phi_meas") if np.any(np.isnan(t[n])) or np.any(t[n] == 0)]
        check("liggghts %s: p-dependent columns filled (%s)" % (label, ",".join(bad) or "all"), float(len(bad)), 0.0)
        print("   volume_source header:", [h for h in header if h.startswith("volume_source")][0])


def lammps_case(triaxkit, ref, work):
    dd = os.path.join(ref, "lammps", "dumps")
    if not os.path.isdir(dd):
        return
    atoms = dump_frames(os.path.join(dd, "atoms.lammpstrj"))
    pairs = dump_frames(os.path.join(dd, "contacts.local"))
    virial = {int(r[0]): r for r in np.loadtxt(os.path.join(dd, "stress.txt"), ndmin=2)}
    t, _, _ = run_triaxkit(triaxkit, [os.path.join(dd, "atoms.lammpstrj"), "--pairs", os.path.join(dd, "contacts.local")],
                           os.path.join(work, "lammps.csv"), "lammps")
    for k, ((step, box, _, _), (_, _, _, P)) in enumerate(zip(atoms, pairs)):
        L = box[:, 1] - box[:, 0]
        V = float(np.prod(L))
        F = P[:, 4:7] + P[:, 7:10]  # normal + tangential force on i
        S = np.einsum("ni,nj->ij", F, -P[:, 11:14]) / V  # branch x_j - x_i = -(p10 p11 p12)
        v = virial[step]
        pt = np.array([[v[4], v[7], v[8]], [v[7], v[5], v[9]], [v[8], v[9], v[6]]])
        # The raw files agree to 1e-5 before fix deform starts (step 2000); in the deforming frames
        # pair/local re-evaluates the damping at output time: 2.5e-4 (the reader test says the same).
        check("lammps step %d: oracle vs LAMMPS virial pressure (stress.txt)" % step,
              rel(-0.5 * (S + S.T), pt), 1e-5 if step == 2000 else 5e-4)
        if t is None:
            continue
        check("lammps step %d: triaxkit volume vs oracle (periodic box)" % step, rel(t["volume"][k], V))
        check("lammps step %d: triaxkit height vs oracle (box z)" % step, rel(t["height"][k], L[2]))
        check("lammps step %d: triaxkit sigma_lw vs oracle" % step, rel(-table_tensor(t, "sigma_lw_", k), S))
    if t is not None:
        check("lammps: no confining pressure -> p-dependent columns empty (count of filled)",
              float(sum(np.count_nonzero(~np.isnan(t[n])) for n in ("q_meas", "phi_meas", "sigma_rad_meas", "delta_q"))), 0.0)


def main():
    if len(sys.argv) != 4:
        print(__doc__)
        return 2
    triaxkit, shared, work = sys.argv[1:]
    ref = os.path.join(shared, "reference")
    if not os.path.isdir(ref):
        print("SKIP: no shared reference data at", ref)
        return 77
    os.makedirs(work, exist_ok=True)
    for case in ("walls_linear_N3000", "periodic_linear_N2000", "membrane_linear_N1000"):
        yade_case(triaxkit, ref, work, case)
    lig_case(triaxkit, ref, work)
    lammps_case(triaxkit, ref, work)
    ours = [e for w, e in checks if "triaxkit" in w or w.startswith("liggghts")]
    print("%d checks, %d failed; largest difference triaxkit vs oracle (relative) %.3g" %
          (len(checks), len(failures), max(ours, default=0.0)))
    for f in failures:
        print("FAILED:", f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
