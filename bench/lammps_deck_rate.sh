#!/usr/bin/env bash
# Rate of the exported LAMMPS deck against our driver on the same scene, interleaved (issue 21).
# Usage: bench/lammps_deck_rate.sh BUILD [STEPS] [SCENE] [REPS]
#   BUILD  build folder with cli/triaxkit and tests/sim/tx_sim_run (e.g. build)
#   STEPS  steps of each run (default 1000): the first STEPS steps of the generation protocol
#   SCENE  default sample_data/scenes/paper_sand_25k.toml, with the rigid servo cylinder
#   REPS   interleaved repetitions (default 2)
# Prints steps/s of triaxkit on 1 thread and of the deck on 2 MPI ranks (LAMMPS loop time), and
# their ratio. Needs lmp and mpirun; run on a quiet machine or state the load (printed).
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=$(realpath "${1:?usage: bench/lammps_deck_rate.sh BUILD [STEPS] [SCENE] [REPS]}")
STEPS=${2:-1000}
SCENE=$(realpath "${3:-sample_data/scenes/paper_sand_25k.toml}")
REPS=${4:-2}
command -v lmp >/dev/null || { echo "lammps_deck_rate: lmp not installed" >&2; exit 2; }
MPIRUN=(mpirun -np 2)
[ "$(id -u)" = 0 ] && MPIRUN=(mpirun --allow-run-as-root -np 2)
W=$(mktemp -d)
trap 'rm -rf "$W"' EXIT
"$BUILD/cli/triaxkit" export lammps "$SCENE" --set lateral.model=rigid_servo_cylinder -o "$W/deck" >/dev/null 2>&1
# the first STEPS steps of the deck's first run (generation growth), nothing after it
sed -e "s/^run             \${growth_steps}/run $STEPS/" -e '/^variable gs_end/,$d' "$W/deck/in.triaxkit" > "$W/deck/rate.lmp"
load() { uptime | sed 's/.*load average/load average/'; }
for rep in $(seq "$REPS"); do
  OMP_NUM_THREADS=1 "$BUILD/tests/sim/tx_sim_run" "$SCENE" "$W/ours.h5" --max-steps "$STEPS" \
    --set lateral.model=rigid_servo_cylinder --set numerics.threads=1 > "$W/ours.out" 2>&1 || true
  ours=$(grep -o 'wall_s [0-9.e+-]*' "$W/ours.out" | awk '{print $2}')
  rm -f "$W"/ours.h5*
  (cd "$W/deck" && "${MPIRUN[@]}" lmp -in rate.lmp -screen none -log rate.log >/dev/null 2>&1)
  lmp_s=$(grep 'Loop time' "$W/deck/rate.log" | tail -1 | awk '{print $4}')
  modify=$(grep '^Modify' "$W/deck/rate.log" | tail -1 | awk '{print $NF}')
  awk -v o="$ours" -v l="$lmp_s" -v n="$STEPS" -v m="$modify" -v ld="$(load)" 'BEGIN {
    printf "rep: triaxkit 1 thread %.1f steps/s | deck 2 ranks %.1f steps/s (Modify %s %%) | ratio %.2f | %s\n",
      n / o, n / l, m, l / o, ld }'
done
