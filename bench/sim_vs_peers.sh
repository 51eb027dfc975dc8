#!/bin/bash
# sim_vs_peers.sh -- tx_sim_bench, LIGGGHTS (Debian `liggghts`) and LAMMPS gran/hertz/history
# (Debian `lammps`, ../shared/reference/lammps/bench.lmp, 1 and 2 MPI ranks) side by side on the same
# scene: ../shared/reference/lammps/data/pack_N<N>.data, periodic, Hertz-Mindlin, dt 2e-7 s,
# 2000 warm-up + NSTEPS timed steps with the box shortened along z at 0.05 1/s
# (../shared/reference/liggghts/bench.lig). Runs are interleaved REPS times; prints
# particle-timesteps/s per core (from the wall time, and from the CPU time, which a busy
# machine distorts less), the ratio triaxkit / each peer and to the fastest peer per set.
# With TX_BASE=<another tx_sim_bench binary> (e.g. one built from main) it runs that one too in every
# set and prints new / base: a kernel change measured against its predecessor in the same run.
# Usage: [TX_BASE=old/tx_sim_bench] bench/sim_vs_peers.sh BUILD_DIR [NSTEPS=5000] [N=5000] [REPS=2]
set -e
BUILD=${1:?build dir}; NSTEPS=${2:-5000}; N=${3:-5000}; REPS=${4:-2}
HERE=$(cd "$(dirname "$0")" && pwd); SHARED=$HERE/../../shared/reference
DATA=$SHARED/lammps/data/pack_N$N.data
if [ ! -f "$DATA" ]; then TMPD=$(mktemp -d); gunzip -c "$DATA.gz" > $TMPD/pack_N$N.data; DATA=$TMPD/pack_N$N.data; fi
# passive OpenMP waiting: on a shared machine spinning threads lose whole time slices at every
# barrier (measured: 2 threads 0.19x of 1 thread spinning, 2.5x passive, same busy minute)
export OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-passive}
OUT=${OUT:-$(mktemp -d /tmp/tx_sim_bench.XXXX)}; mkdir -p "$OUT"; echo "# logs in $OUT; load $(cut -d' ' -f1-3 /proc/loadavg)"
have_lig=$(command -v liggghts || true); have_lmp=$(command -v lmp || true); have_mpi=$(command -v mpirun || true)
for r in $(seq 1 $REPS); do
  [ -n "${TX_BASE:-}" ] && nice -n 5 "$TX_BASE" "$DATA" "$NSTEPS" 1 2 > $OUT/txbase_r$r.txt
  nice -n 5 "$BUILD/bench/tx_sim_bench" "$DATA" "$NSTEPS" 1 2 > $OUT/tx_r$r.txt
  for np in 1 2; do
    [ -z "$have_lig" ] && continue
    [ $np = 2 ] && [ -z "$have_mpi" ] && continue
    launch=""; [ $np = 2 ] && launch="mpirun --allow-run-as-root --bind-to none -np 2"
    ( cd $OUT && /usr/bin/time -f "cpu_s %U %S" -o lig_np${np}_r$r.time nice -n 5 $launch liggghts -in $SHARED/liggghts/bench.lig \
        -var data "$DATA" -var nsteps $NSTEPS -log lig_np${np}_r$r.log > lig_np${np}_r$r.screen 2>&1 )
  done
  # LAMMPS gran/hertz/history (the deck's pstyle hertzhist), 1 and 2 MPI ranks
  for np in 1 2; do
    [ -z "$have_lmp" ] && continue
    [ $np = 2 ] && [ -z "$have_mpi" ] && continue
    launch=""; [ $np = 2 ] && launch="mpirun --allow-run-as-root --bind-to none -np 2"
    ( cd $OUT && /usr/bin/time -f "cpu_s %U %S" -o lmp_np${np}_r$r.time nice -n 5 $launch lmp -in $SHARED/lammps/bench.lmp \
        -var data "$DATA" -var nsteps $NSTEPS -var pstyle hertzhist -log lmp_np${np}_r$r.log > lmp_np${np}_r$r.screen 2>&1 )
  done
  /usr/bin/python3 - "$OUT" "$r" "$N" <<'PY'
import re, sys, os
out, r, N = sys.argv[1], sys.argv[2], int(sys.argv[3])
def read_tx(path, tag):
    rates = {}
    for line in open(path):
        m = re.match(r"threads (\d+) cpu_s ([\d.]+) wall_s ([\d.]+) per_core_by_cpu ([\d.e+]+).*per_core ([\d.e+]+)", line)
        if m: rates[int(m.group(1))] = dict(cpu=float(m.group(4)), wall=float(m.group(5)))
        if line.startswith("threads"): print(tag, line.strip())
    return rates
tx = read_tx(f"{out}/tx_r{r}.txt", "triaxkit:")
if os.path.exists(f"{out}/txbase_r{r}.txt"):
    base = read_tx(f"{out}/txbase_r{r}.txt", "triaxkit base:")
    for np_ in (1, 2):
        if np_ in base and np_ in tx:
            print(f"set {r} np {np_}: triaxkit new / base {tx[np_]['wall']/base[np_]['wall']:.2f} (wall) "
                  f"{tx[np_]['cpu']/base[np_]['cpu']:.2f} (cpu)")
for np_ in (1, 2):
    t = tx.get(np_)
    best = None
    for tag, peer in (("lig", "LIGGGHTS"), ("lmp", "LAMMPS")):
        log = f"{out}/{tag}_np{np_}_r{r}.log"
        if not os.path.exists(log): continue
        m = re.findall(r"^Loop time of ([\d.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms", open(log).read(), re.M)
        if not m: continue
        loop, p, steps, n = float(m[-1][0]), int(m[-1][1]), int(m[-1][2]), int(m[-1][3])
        wall_rate = n * steps / loop / p
        c = open(f"{out}/{tag}_np{np_}_r{r}.time").read().split()
        cpu = float(c[1]) + float(c[2])  # whole process incl. 2000 warm-up steps: scale
        cpu_rate = n * (steps + 2000) / cpu
        if best is None or wall_rate > best[1]: best = (peer, wall_rate)
        print(f"set {r} np {np_}: {peer} {wall_rate:.3g} (wall) {cpu_rate:.3g} (cpu) particle-steps/s/core;"
              + (f" triaxkit {t['wall']:.3g} (wall) {t['cpu']:.3g} (cpu); ratio {t['wall']/wall_rate:.2f} (wall) {t['cpu']/cpu_rate:.2f} (cpu)" if t else ""))
    if best and t:
        print(f"set {r} np {np_}: triaxkit / fastest peer ({best[0]}) {t['wall']/best[1]:.2f} (wall, per core)")
PY
done
