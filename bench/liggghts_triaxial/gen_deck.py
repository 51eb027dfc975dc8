#!/usr/bin/env python3
"""Write a LIGGGHTS 3.8 deck of triaxkit's rigid-walled triaxial test (rigid_servo_cylinder).

usage: gen_deck.py EXPORT_DIR OUT_DIR [--walls N] [--chunk STEPS] [--relax STEPS] [--dt-from RUN.csv]

EXPORT_DIR is the folder written by `triaxkit export lammps SCENE --from RUN --frame K`
(scene.toml, triaxkit-lammps.toml, grains.data). OUT_DIR gets grains.data (atom_style
granular), meshes/*.stl and in.liggghts. Pure Python (no numpy): the machine has none.
--dt-from takes the timestep of the shear from `triaxkit analyze RUN.h5` (time/step of its shear
frames): after a jammed generation the driver shrinks dt, and the export's timestep is the run's
first one (1.2 % larger on the default sand).

LIGGGHTS has no radially scaling mesh, so the servo-controlled cylinder becomes a prism of N
planar walls (each a `fix mesh/surface/stress/servo` moving along its own outward normal);
README.md beside this script lists what maps exactly and what is approximated.
"""
import csv
import math
import os
import re
import sys
import tomllib


def parse_args(argv):
    if len(argv) < 3:
        sys.exit(__doc__)
    opts = {"walls": 24, "chunk": 1000, "relax": 12573, "dt-from": ""}
    rest = argv[3:]
    while rest:
        key = rest.pop(0).lstrip("-")
        if key not in opts or not rest:
            sys.exit(f"gen_deck.py: unknown or incomplete option --{key}")
        val = rest.pop(0)
        opts[key] = val if key == "dt-from" else int(val)
    return argv[1], argv[2], opts


def shear_dt(path):
    """dt of the shear stage of a triaxkit analysis table: (t_last - t_first)/(steps) of stage 3."""
    with open(path) as f:
        rows = list(csv.reader(f))
    head = [re.sub(r" \[.*", "", h) for h in rows[0]]
    shear = [dict(zip(head, r)) for r in rows[1:] if dict(zip(head, r))["stage"] == "3"]
    if len(shear) < 2:
        sys.exit(f"{path}: fewer than two shear frames (stage 3)")
    a, b = shear[0], shear[-1]
    return (float(b["time"]) - float(a["time"])) / (int(b["step"]) - int(a["step"]))


def read_grains(path):
    """Grains (type 1) of a triaxkit LAMMPS export: id -> (d, rho, x, y, z), id -> velocity row."""
    atoms, vels, section = {}, {}, None
    with open(path) as f:
        for line in f:
            s = line.split("#")[0].strip()
            if not s:
                continue
            if s in ("Atoms", "Velocities"):
                section = s
                continue
            w = s.split()
            if section == "Atoms" and w[1] == "1":
                atoms[int(w[0])] = [float(v) for v in w[2:7]]
            elif section == "Velocities" and int(w[0]) in atoms:
                vels[int(w[0])] = [float(v) for v in w[1:7]]
    if not atoms:
        sys.exit(f"{path}: no grains (type 1) in the Atoms section")
    return atoms, vels


def stl(path, tris):
    with open(path, "w") as f:
        f.write("solid wall\n")
        for a, b, c in tris:
            f.write("facet normal 0 0 0\nouter loop\n")
            for p in (a, b, c):
                f.write("vertex %.17g %.17g %.17g\n" % p)
            f.write("endloop\nendfacet\n")
        f.write("endsolid wall\n")


def quad(p0, p1, p2, p3):
    return [(p0, p1, p2), (p0, p2, p3)]


def main():
    exp, out, o = parse_args(sys.argv)
    with open(os.path.join(exp, "scene.toml"), "rb") as f:
        sc = tomllib.load(f)
    with open(os.path.join(exp, "triaxkit-lammps.toml"), "rb") as f:
        meta = tomllib.load(f)
    if sc["lateral"]["model"] != "rigid_servo_cylinder":
        sys.exit("gen_deck.py: the export must be of lateral.model = rigid_servo_cylinder")
    atoms, vels = read_grains(os.path.join(exp, "grains.data"))
    n_w = o["walls"]
    p = sc["loading"]["confining_pressure"]
    h0 = meta["initial_height"]
    r_cyl = meta["initial_diameter"] / 2
    dt = shear_dt(o["dt-from"]) if o["dt-from"] else meta["timestep"]
    gg, gp, gm = (sc["materials"][k] for k in ("grain_grain", "grain_platen", "grain_membrane"))
    alpha = sc["damping"]["local"]
    v_shear = sc["loading"]["shear_velocity"]
    target = sc["loading"]["target_axial_strain"]
    skin = sc["numerics"]["skin"] or 0.15 * sc["grains"]["d50"]
    radii = [a[0] / 2 for a in atoms.values()]
    rmin, rmax = min(radii), max(radii)
    zmin = min(a[4] for a in atoms.values())
    if zmin < 0:
        sys.exit("gen_deck.py: expected the bottom platen face at z = 0 (triaxkit's frame)")

    # Equal area: a prism of inradius d0 holds the cylinder's volume (N tan(pi/N) d0^2 = pi R^2).
    half = math.pi / n_w
    d0 = r_cyl * math.sqrt(math.pi / (n_w * math.tan(half)))
    # Our wall is concave (1/R* = 1/r - 1/R); a plane gives R* = r. One factor on the wall's E*
    # (minimax over the grain sizes present, at the start radius) keeps sqrt(R*) E* within err.
    g = [math.sqrt(r_cyl / (r_cyl - r)) for r in (rmin, rmax)]
    f_curv = math.sqrt(g[0] * g[1])
    curv_err = g[1] / f_curv - 1
    # triaxkit's wall contact uses the membrane's E, nu alone (a rigid grain against the wall);
    # LIGGGHTS mixes both sides: pick the wall E that makes LIGGGHTS' E* equal ours x f_curv.
    e_star = f_curv * gm["youngs_modulus"] / (1 - gm["poisson_ratio"] ** 2)
    inv_w = 1 / e_star - (1 - gg["poisson_ratio"] ** 2) / gg["youngs_modulus"]
    e_wall = (1 - gm["poisson_ratio"] ** 2) / inv_w

    os.makedirs(os.path.join(out, "meshes"), exist_ok=True)
    os.makedirs(os.path.join(out, "out"), exist_ok=True)
    box_xy, z_lo, z_hi = 2.0 * d0, -0.2 * h0, 1.2 * h0
    with open(os.path.join(out, "grains.data"), "w") as f:
        f.write(f"# {len(atoms)} grains of {meta['source']} (from gen_deck.py)\n\n")
        f.write(f"{len(atoms)} atoms\n3 atom types\n\n")
        f.write(f"{-box_xy:.17g} {box_xy:.17g} xlo xhi\n{-box_xy:.17g} {box_xy:.17g} ylo yhi\n")
        f.write(f"{z_lo:.17g} {z_hi:.17g} zlo zhi\n\nAtoms\n\n")
        for i, a in sorted(atoms.items()):
            f.write("%d 1 %.17g %.17g %.17g %.17g %.17g\n" % (i, *a))
        f.write("\nVelocities\n\n")
        for i, v in sorted(vels.items()):
            f.write("%d %.17g %.17g %.17g %.17g %.17g %.17g\n" % (i, *v))

    # lateral walls: rectangles through the prism's faces, 1.6 x wider than a face so that no
    # gap opens at a corner while the walls move out (the radius grows ~7 % to 10 % strain)
    wz0, wz1 = -0.1 * h0, 1.1 * h0
    hw = 1.6 * d0 * math.tan(half)
    for i in range(n_w):
        th = 2 * math.pi * i / n_w
        c, s = math.cos(th), math.sin(th)
        cx, cy = d0 * c, d0 * s
        pts = [(cx - hw * s, cy + hw * c), (cx + hw * s, cy - hw * c)]
        stl(os.path.join(out, "meshes", f"wall{i}.stl"),
            quad((*pts[0], wz0), (*pts[1], wz0), (*pts[1], wz1), (*pts[0], wz1)))
    hp = 1.5 * d0
    for name, z in (("bot", 0.0), ("top", h0)):
        stl(os.path.join(out, "meshes", f"{name}.stl"), quad((-hp, -hp, z), (hp, -hp, z), (hp, hp, z), (-hp, hp, z)))

    k_p = lateral_kp(sc, p, h0, d0, half, dt)
    k_top = platen_kp(sc, p, r_cyl, dt)
    n_shear = int(round(target * h0 / (v_shear * dt)))
    n_chunks = -(-n_shear // o["chunk"])
    with open(os.path.join(out, "in.liggghts"), "w") as f:
        f.write(deck(locals()))
    print(f"gen_deck.py: {len(atoms)} grains, {n_w} lateral walls (inradius {d0 * 1e3:.5f} mm for R = "
          f"{r_cyl * 1e3:.5f} mm), wall E {e_wall:.6g} Pa (curvature factor {f_curv:.5f}, within "
          f"{100 * curv_err:.2f} % for r = {rmin * 1e3:.4f}..{rmax * 1e3:.4f} mm), dt {dt:.6g} s, "
          f"shear {n_shear} steps in {n_chunks} chunks of {o['chunk']}", file=sys.stderr)


def lateral_kp(sc, p, h0, d0, half, dt):
    """LIGGGHTS' servo is v = vel_max kp (F - F_t)/|F_t|; ours v = gain (F - F_t)/(K dt).
    Equal when kp = gain |F_t| / (K dt vel_max); K (the summed Hertz stiffness of a face's
    contacts) is estimated at p: ~ one contact per d50^2 of face, each 3/2 (k_n^2 r)^(1/3) F^(1/3)."""
    d50 = sc["grains"]["d50"]
    gm = sc["materials"]["grain_membrane"]
    kn = 4 / 3 * gm["youngs_modulus"] / (1 - gm["poisson_ratio"] ** 2)
    face = 2 * d0 * math.tan(half) * h0
    f_c = p * d50 * d50
    k_face = face / (d50 * d50) * 1.5 * (kn * kn * d50 / 2) ** (1 / 3) * f_c ** (1 / 3)
    return sc["lateral"]["servo_gain"] * p * face / (k_face * dt * sc["lateral"]["max_velocity"])


def platen_kp(sc, p, r_cyl, dt):
    """As lateral_kp for the top platen (grain-platen Hertz stiffness, one contact per d50^2)."""
    d50 = sc["grains"]["d50"]
    gg, gp = sc["materials"]["grain_grain"], sc["materials"]["grain_platen"]
    e_star = 1 / ((1 - gg["poisson_ratio"] ** 2) / gg["youngs_modulus"]
                  + (1 - gp["poisson_ratio"] ** 2) / gp["youngs_modulus"])
    kn = 4 / 3 * e_star
    area = math.pi * r_cyl ** 2
    f_c = p * d50 * d50
    k_all = area / (d50 * d50) * 1.5 * (kn * kn * d50 / 2) ** (1 / 3) * f_c ** (1 / 3)
    return sc["loading"]["platen_servo_gain"] * p * area / (k_all * dt * sc["loading"]["platen_max_velocity"])


def deck(v):
    L = []
    head(L.append, v)
    walls(L.append, v)
    records(L.append, v)
    stages(L.append, v)
    return "\n".join(L) + "\n"


def head(w, v):
    sc, gg, gp, gm = v["sc"], v["gg"], v["gp"], v["gm"]
    w(f"# in.liggghts -- written by bench/liggghts_triaxial/gen_deck.py from {v['exp']}")
    w(f"# triaxkit scene '{sc['name']}', lateral.model = rigid_servo_cylinder, start {v['meta']['source']}")
    w(f"# lateral cylinder -> prism of {v['n_w']} planar servo walls (equal area); stage 2: relax at p")
    w("# (top platen and walls servo-controlled), stage 3: top platen down at the shear velocity,")
    w("# bottom fixed, walls at p. Run: liggghts -in in.liggghts -log log.liggghts > screen.txt")
    w(f"variable p equal {v['p']!r}")
    w(f"variable vshear equal {v['v_shear']!r}")
    w(f"variable alpha equal {v['alpha']!r}")
    w("units si\natom_style granular\natom_modify map array\nboundary f f f\nnewton off")
    w("communicate single vel yes\nhard_particles yes\nsoft_particles yes")
    w("read_data grains.data")
    w(f"neighbor {v['skin']!r} bin\nneigh_modify delay 0 every 1 check yes")
    w("# types: 1 grains, 2 platens, 3 lateral walls")
    w(f"fix m1 all property/global youngsModulus peratomtype {gg['youngs_modulus']!r} "
      f"{gp['youngs_modulus']!r} {v['e_wall']!r}")
    w(f"fix m2 all property/global poissonsRatio peratomtype {gg['poisson_ratio']!r} "
      f"{gp['poisson_ratio']!r} {gm['poisson_ratio']!r}")
    e11, e12, e13 = gg["restitution"], gp["restitution"], gm["restitution"]
    w(f"fix m3 all property/global coefficientRestitution peratomtypepair 3 {e11} {e12} {e13} "
      f"{e12} 0.5 0.5 {e13} 0.5 0.5")
    m11, m12 = gg["friction"], gp["friction"]
    w(f"fix m4 all property/global coefficientFriction peratomtypepair 3 {m11} {m12} 0 {m12} 0 0 0 0 0")
    w("pair_style gran model hertz tangential history\npair_coeff * *")
    w(f"timestep {v['dt']!r}")


def walls(w, v):
    sc, n_w = v["sc"], v["n_w"]
    w("fix bot all mesh/surface/stress file meshes/bot.stl type 2 stress on")
    w(f"fix tops all mesh/surface/stress/servo file meshes/top.stl type 2 stress on com 0 0 {v['h0']!r} "
      f"ctrlPV force axis 0 0 1 target_val {-v['p'] * math.pi * v['r_cyl'] ** 2!r} "
      f"vel_max {sc['loading']['platen_max_velocity']!r} kp {v['k_top']!r}")
    vmax = sc["lateral"]["max_velocity"]
    f0 = -v["p"] * v["h0"] * 2 * v["d0"] * math.tan(v["half"])
    for i in range(n_w):
        th = 2 * math.pi * i / n_w
        c, s = math.cos(th), math.sin(th)
        w(f"fix w{i} all mesh/surface/stress/servo file meshes/wall{i}.stl type 3 stress on "
          f"com {v['d0'] * c!r} {v['d0'] * s!r} {v['h0'] / 2!r} ctrlPV force axis {c!r} {s!r} 0 "
          f"target_val {f0!r} vel_max {vmax!r} kp {v['k_p']!r}")
        w(f"variable d{i} equal f_w{i}[7]*{c!r}+f_w{i}[8]*{s!r}")
        w(f"variable F{i} equal f_w{i}[1]*{c!r}+f_w{i}[2]*{s!r}")
    wall_gran(w, n_w, "tops")
    damping(w)
    w("fix integr all nve/sphere")


def wall_gran(w, n_w, top):
    # LIGGGHTS 3.8 allows one mesh wall/gran fix: all meshes in it (frictionless walls: no history)
    meshes = " ".join(["bot", top] + [f"w{i}" for i in range(n_w)])
    w(f"fix walls all wall/gran model hertz tangential history mesh n_meshes {n_w + 2} meshes {meshes}")


def damping(w):
    w("# Cundall local damping on forces, after the walls (F = the contact resultant); no torque fix")
    for a in "xyz":
        w(f"variable dmp{a} atom -v_alpha*abs(f{a})*((v{a}>0)-(v{a}<0))")
    w("fix dmp all addforce v_dmpx v_dmpy v_dmpz")


def records(w, v):
    n_w = v["n_w"]
    cdel, sdel = math.cos(2 * v["half"]), math.sin(2 * v["half"])
    for i in range(n_w):
        a, b = (i - 1) % n_w, (i + 1) % n_w
        w(f"variable L{i} equal (v_d{a}+v_d{b}-2*v_d{i}*{cdel!r})/{sdel!r}")
    w(f"variable Lbar equal ({'+'.join(f'v_d{i}' for i in range(n_w))})*{2 * math.tan(v['half']) / n_w!r}")
    w("variable area equal 0.5*(" + "+".join(f"v_d{i}*v_L{i}" for i in range(n_w)) + ")")
    w("variable perim equal " + "+".join(f"v_L{i}" for i in range(n_w)))
    w("variable Flat equal " + "+".join(f"v_F{i}" for i in range(n_w)))
    w("variable H equal f_tops[9]\nvariable Ftop equal f_tops[3]")
    w("variable pw equal v_Flat/(v_perim*v_H)")
    w("variable stop equal v_Ftop/v_area")
    w("variable sbot equal -f_bot[3]/v_area")
    w("variable tstep equal step")
    w("thermo_style custom step atoms ke v_pw v_stop v_H cpu\nthermo 10000\nthermo_modify norm no lost error")
    w("fix rec all print 1000 \"${tstep} ${H} ${area} ${perim} ${Flat} ${pw} ${stop} ${sbot}\" "
      "file out/record.txt screen no title \"# step H[m] area[m2] perimeter[m] F_lateral[N] sigma_lat[Pa] "
      "sigma_top[Pa] sigma_bot[Pa]\"")
    w("fix recw all print 1000 \"${tstep} " + " ".join(f"${{d{i}}}" for i in range(n_w)) + " "
      + " ".join(f"${{F{i}}}" for i in range(n_w)) + "\" file out/walls.txt screen no title "
      f"\"# step d_0..d_{n_w - 1}[m] (distance of each wall from the axis) F_0..F_{n_w - 1}[N] (normal force)\"")


def stages(w, v):
    n_w, chunk = v["n_w"], v["o"]["chunk"]
    # the target of each wall is p x (its face now) x H, set every chunk (target_val is a number)
    w("# stage 2: relax at p (the data file carries no tangential springs)")
    w("run 0")
    w(f"variable k loop {-(-v['o']['relax'] // chunk)}\nlabel relax")
    targets(w, n_w)
    w("fix_modify tops servo/target_val $(-v_p*v_area)")
    w(f"run {chunk} pre no post no\nnext k\njump SELF relax")
    w("# stage 3: the servo top platen is swapped for a mesh moved at the shear velocity (same place)")
    w("variable s0 equal $(step)\nvariable H0 equal $(v_H)")
    w("print \"TRIAXKIT_SHEAR_START step ${s0} H0 ${H0} sigma_lat $(v_pw) sigma_top $(v_stop)\"")
    w("unfix dmp\nunfix walls\nunfix tops")
    w(f"fix top all mesh/surface/stress file meshes/top.stl type 2 move 0 0 $(v_H0-{v['h0']!r}) stress on")
    wall_gran(w, n_w, "top")
    damping(w)
    w("fix mtop all move/mesh mesh top linear 0. 0. -${vshear}")
    w(f"variable H equal v_H0-${{vshear}}*{v['dt']!r}*(step-v_s0)\nvariable Ftop equal f_top[3]")
    w("run 0")
    w(f"variable j loop {v['n_chunks']}\nlabel shear")
    targets(w, n_w)
    w(f"run {chunk} pre no post no\nnext j\njump SELF shear")
    w("print \"TRIAXKIT_DONE step $(step) eps_a $(1-v_H/v_H0) q $(v_stop-v_pw) Pa\"")


def targets(w, n_w):
    # Every wall gets p H Lbar, Lbar = the face of the regular prism of the mean distance. The
    # polygon's perimeter is exactly N Lbar for any distances (sum of L_i), so the walls' mean
    # pressure is p. Per-wall targets p H L_i (L_i from the neighbours) were unstable: a wall
    # moving out shrinks its own target by 7.5 p H per metre, comparable to the grains' stiffness
    # on a face, and a zig-zag of the walls grew from 3.5 % strain until faces vanished (L_i < 0).
    for i in range(n_w):
        w(f"fix_modify w{i} servo/target_val $(-v_p*v_H*v_Lbar)")


if __name__ == "__main__":
    main()
