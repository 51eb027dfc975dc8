#!/usr/bin/env bash
# Whole triaxial test, triaxkit against LIGGGHTS 3.8 (issue 20, item 3): the default sand with the
# rigid servo cylinder, 2000 grains, 60 kPa, sheared to 10 %; both on one core, one after the other.
#   bench/liggghts_triaxial/run.sh [OUT_DIR]      (from the source tree, after scripts/build)
# Needs: build/cli/triaxkit, /usr/bin/liggghts (Debian liggghts), python3, /usr/bin/time.
# Steps: 1 triaxkit simulate (timed; its progress log dates the stages), 2 triaxkit analyze,
# 3 export of the consolidated state (the run's first shear frame) as a LAMMPS data file,
# 4 gen_deck.py: the LIGGGHTS deck of the same test from it, 5 LIGGGHTS (timed), 6 compare.py.
# CPU time on the project machine: ~4 min ours (whole run), ~16 min LIGGGHTS; both at nice 5.
set -euo pipefail
SRC=$(cd "$(dirname "$0")/../.." && pwd)
HERE=$SRC/bench/liggghts_triaxial
OUT=$(mkdir -p "${1:-lig_triaxial_out}" && cd "${1:-lig_triaxial_out}" && pwd)
TX=${TRIAXKIT:-$SRC/build/cli/triaxkit}
SCENE=$SRC/sample_data/scenes/default_sand.toml
SET=(--set lateral.model=rigid_servo_cylinder)
command -v liggghts >/dev/null || { echo "run.sh: liggghts not found (apt-get install liggghts)" >&2; exit 2; }
[ -x "$TX" ] || { echo "run.sh: $TX not built (scripts/build)" >&2; exit 2; }
cd "$OUT"
uptime | tee load_before.txt

# 1-2: our run, the whole test (generation, consolidation, shear) on one thread
/usr/bin/time -f '%e %U %S' -o ours.time nice -n 5 "$TX" simulate "$SCENE" "${SET[@]}" --threads 1 \
  -o ours.h5 --overwrite --no-xdmf 2> ours.log
"$TX" analyze ours.h5 -o ours_analysis.csv 2> analyze.log
uptime | tee load_mid.txt

# 3-5: LIGGGHTS from our consolidated state
"$TX" export lammps "$SCENE" "${SET[@]}" --from ours.h5 -o export --overwrite 2> export.log
rm -rf lig && python3 "$HERE/gen_deck.py" export lig --dt-from ours_analysis.csv
(cd lig && /usr/bin/time -f '%e %U %S' -o ../lig.time nice -n 5 liggghts -in in.liggghts -log log.liggghts > screen.txt)
uptime | tee load_after.txt

# 6
python3 "$HERE/compare.py" ours_analysis.csv ours.log ours.time lig lig.time | tee compare.md
