#!/usr/bin/env bash
# The whole driver against the kernel (issue 20, item 3): particle-steps/s of the shear stage of
# `triaxkit simulate` on the default scene (faceted membrane, 2000 grains, one thread) beside
# `tx_sim_bench` on a periodic packing of the same N (one thread), interleaved, ratio printed.
#   bench/driver_rate.sh BUILD [REPS] [STRAIN] [OUT_DIR]
# BUILD: the build folder (cli/triaxkit, bench/tx_sim_bench). STRAIN: shear target of the short
# simulate runs (default 0.01: ~41,000 shear steps). The packing pack_N2000.data is made once with
# ../shared/reference/lammps/pack.lmp (LAMMPS, `apt-get install lammps`) if OUT_DIR lacks it.
# The simulate rate is the shear stage's: (shear steps x N) / (total wall - elapsed at the first
# `progress: shear` line), from the run's own log; and by CPU time: the process's utime + stime
# (/proc/PID/stat, polled every 0.1 s) from that line to its exit, against tx_sim_bench's cpu_s.
# On a loaded machine the CPU-time ratio is the steadier one (both are printed).
set -euo pipefail
SRC=$(cd "$(dirname "$0")/.." && pwd)
BUILD=$(cd "${1:?usage: driver_rate.sh BUILD [REPS] [STRAIN] [OUT_DIR]}" && pwd)
REPS=${2:-2}
STRAIN=${3:-0.01}
OUT=$(mkdir -p "${4:-driver_rate_out}" && cd "${4:-driver_rate_out}" && pwd)
REF=$SRC/../shared/reference/lammps
cd "$OUT"
if [ ! -s pack_N2000.data ]; then
  nice -n 5 lmp -in "$REF/pack.lmp" -var N 2000 -var seed 4711 -var out pack_N2000_raw -log pack_N2000.log -screen none
  python3 "$REF/clean_data.py" pack_N2000_raw.data pack_N2000.data "N=2000 packing of pack.lmp (seed 4711)"
fi

SHEAR_PY='
import re, sys
t = open(sys.argv[1]).read()
s = re.search(r"progress: shear step (\d+) .*? elapsed (\d+) s", t)
e = re.search(r"(\d+) grains, (\d+) steps, \d+ frames, .*?, ([\d.]+) s wall", t)
n, steps, wall = int(e.group(1)), int(e.group(2)) - int(s.group(1)), float(e.group(3)) - float(s.group(2))
print(f"{n * steps / wall:.4g} {n * steps / float(sys.argv[2]):.4g} {steps} {wall:.1f}")
'
cpu_ticks() { awk '{print $14 + $15}' "/proc/$1/stat" 2>/dev/null || true; }
run_simulate() {  # rep -> CPU seconds of the shear stage (the log is sim_REP.log)
  nice -n 5 "$BUILD/cli/triaxkit" simulate "$SRC/sample_data/scenes/default_sand.toml" --threads 1 \
    --set loading.target_axial_strain="$STRAIN" -o "sim_$1.h5" --overwrite --no-xdmf > /dev/null 2> "sim_$1.log" &
  local pid=$! start="" last=0 now
  while now=$(cpu_ticks "$pid"); [ -n "$now" ]; do
    last=$now
    if [ -z "$start" ] && grep -q "progress: shear" "sim_$1.log"; then start=$now; fi
    sleep 0.1
  done
  wait "$pid"
  python3 -c "print(($last - ${start:-0}) / $(getconf CLK_TCK))"
}

echo "# driver_rate.sh $(date -u +%FT%TZ) $(uptime)"
echo "# set | kernel wall, CPU [particle-steps/s] | simulate shear wall, CPU | shear steps, wall [s] | ratio wall, CPU"
for rep in $(seq 1 "$REPS"); do
  read -r kw kc <<< "$(nice -n 5 "$BUILD/bench/tx_sim_bench" pack_N2000.data 20000 1 | awk '/^threads/ {
    for (i = 1; i < NF; i++) { if ($i == "particle_steps_per_s") w = $(i + 1); if ($i == "per_core_by_cpu") c = $(i + 1) }
    print w, c }')"
  cpu=$(run_simulate "$rep")
  read -r sw sc steps wall <<< "$(python3 -c "$SHEAR_PY" "sim_$rep.log" "$cpu")"
  echo "$rep | $kw $kc | $sw $sc | $steps $wall | $(python3 -c "print(f'{$sw / $kw:.3f} {$sc / $kc:.3f}')")"
done
echo "# $(uptime)"
