#!/usr/bin/env python3
"""Compare triaxkit's rigid-walled test with the LIGGGHTS deck of gen_deck.py: the same test?
and how fast to the same strain?

usage: compare.py OURS_ANALYSIS.csv OURS_STDERR.log OURS.time LIG_DIR LIG.time

OURS_ANALYSIS.csv: `triaxkit analyze RUN.h5 -o ...` (eps_a, eps_v, q_meas, sigma_g2_rad of the
shear frames); OURS_STDERR.log: simulate's progress lines (the first `progress: shear` line
gives the elapsed time at the start of the shear) and its summary line (total wall time);
*.time: `/usr/bin/time -f '%e %U %S'` of each run (wall, user, sys seconds).
LIG_DIR: the deck's folder (out/record.txt, log.liggghts). Pure Python (no numpy here).
"""
import csv
import re
import sys

STRAINS = (0.02, 0.05, 0.10)


def ours_curve(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    head = [re.sub(r" \[.*", "", h) for h in rows[0]]
    out = []
    for r in rows[1:]:
        d = dict(zip(head, r))
        if d["stage"] == "3":
            out.append((float(d["eps_a"]), float(d["q_meas"]), float(d["eps_v"]), float(d["sigma_g2_rad"])))
    return out


def ours_times(log):
    text = open(log).read()
    shear = re.search(r"progress: shear step (\d+) .*? elapsed (\d+) s", text)
    summary = re.search(r"(\d+) grains, (\d+) steps, \d+ frames, dt = \S+ s .*?, ([\d.]+) s wall", text)
    if not (shear and summary):
        sys.exit(f"{log}: no 'progress: shear' line or no summary line")
    return int(summary.group(1)), int(shear.group(1)), int(summary.group(2)), float(shear.group(2)), float(
        summary.group(3))


def lig_curve(folder):
    rows = []
    with open(f"{folder}/out/record.txt") as f:
        for line in f:
            if not line.startswith("#"):
                rows.append([float(x) for x in line.split()])
    log = open(f"{folder}/log.liggghts").read()
    m = re.search(r"TRIAXKIT_SHEAR_START step (\d+) H0 (\S+)", log)
    if not m:
        sys.exit(f"{folder}/log.liggghts: no TRIAXKIT_SHEAR_START line")
    s0, h0 = int(m.group(1)), float(m.group(2))
    at0 = [r for r in rows if int(r[0]) == s0][0]
    v0 = at0[1] * at0[2]
    curve = []
    for step, h, area, _perim, _flat, pw, stop, sbot in rows:
        if step > s0:
            curve.append((1 - h / h0, 0.5 * (stop + sbot) - PRESSURE, 1 - h * area / v0, pw))
    # wall time of the shear: the loop times of the runs after the start line
    loops = [float(x) for x in re.findall(r"Loop time of (\S+) on \d+ procs for \d+ steps", log[m.end():])]
    steps = sum(int(x) for x in re.findall(r"Loop time of \S+ on \d+ procs for (\d+) steps", log[m.end():]))
    all_steps = sum(int(x) for x in re.findall(r"Loop time of \S+ on \d+ procs for (\d+) steps", log))
    return curve, sum(loops), steps, all_steps


def at(curve, eps):
    for (e0, *a), (e1, *b) in zip(curve, curve[1:]):
        if e0 <= eps <= e1 + 1e-9:
            t = (eps - e0) / (e1 - e0) if e1 > e0 else 0
            return [x + t * (y - x) for x, y in zip(a, b)]
    return [float("nan")] * 3


def times(path):
    # the last line of /usr/bin/time -f '%e %U %S' (a killed run has a "Command terminated" line first)
    wall, user, sys_ = (float(x) for x in open(path).read().split()[-3:])
    return wall, user + sys_


PRESSURE = 60000.0


def main():
    if len(sys.argv) != 6:
        sys.exit(__doc__)
    ours = ours_curve(sys.argv[1])
    n, s_shear0, s_end, t_shear0, t_all = ours_times(sys.argv[2])
    o_wall, o_cpu = times(sys.argv[3])
    lig, lig_loop, lig_steps, lig_all = lig_curve(sys.argv[4])
    l_wall, l_cpu = times(sys.argv[5])
    o_steps, o_time = s_end - s_shear0, t_all - t_shear0
    print("| strain | q ours [kPa] | q LIGGGHTS [kPa] | eps_v ours | eps_v LIGGGHTS | sigma_lat ours / LIGGGHTS [kPa] |")
    print("|---|---|---|---|---|---|")
    for e in STRAINS:
        qo, vo, po = at(ours, e)
        ql, vl, pl = at(lig, e)
        print(f"| {100 * e:.0f} % | {qo / 1e3:.2f} | {ql / 1e3:.2f} | {vo:+.5f} | {vl:+.5f} | {po / 1e3:.2f} / {pl / 1e3:.2f} |")
    print()
    print("| | shear steps | shear wall [s] | particle-steps/s (shear, wall) | whole run: steps, wall, CPU [s] "
          "| particle-steps/s (whole run, CPU) |")
    print("|---|---|---|---|---|---|")
    print(f"| triaxkit simulate | {o_steps} | {o_time:.0f} | {n * o_steps / o_time:.3g} | {s_end}, {o_wall:.0f}, "
          f"{o_cpu:.0f} | {n * s_end / o_cpu:.3g} |")
    print(f"| LIGGGHTS 3.8 | {lig_steps} | {lig_loop:.0f} | {n * lig_steps / lig_loop:.3g} | {lig_all}, {l_wall:.0f}, "
          f"{l_cpu:.0f} | {n * lig_all / l_cpu:.3g} |")
    if lig and lig[-1][0] < STRAINS[-1] - 1e-4:
        print(f"\nLIGGGHTS stopped at eps_a = {100 * lig[-1][0]:.2f} % ({lig_steps} of {o_steps} shear steps); "
              f"its time to 10 % at its own rate per step: {lig_loop / lig_steps * o_steps:.0f} s wall (extrapolated)")
    print()
    print(f"LIGGGHTS / triaxkit: shear wall time {lig_loop / o_time:.2f}, shear wall time per step "
          f"{(lig_loop / lig_steps) / (o_time / o_steps):.2f}, CPU time per step (whole runs: ours with "
          f"generation and consolidation, LIGGGHTS with its relaxation) {(l_cpu / lig_all) / (o_cpu / s_end):.2f}")


if __name__ == "__main__":
    main()
