#!/usr/bin/env bash
# The test suite in several pytest processes, in two lanes that run side by side (CI has two
# cores; every test process runs Taichi on one CPU thread, see tests/conftest.py).
#
# Several processes because one Taichi process can only allocate so many fields (each model,
# collider and scene allocates its own): the whole suite in one process runs out of them (a
# segfault in from_numpy late in the run). Every group runs; each group's output is printed
# when its lane ends; the script fails if any group failed.
set -uo pipefail
PY=${1:-.venv/bin/python}
LOGS=$(mktemp -d)
trap 'rm -rf "$LOGS"' EXIT

# group name | pytest arguments
GARMENT_RUNS=(tests/app/test_pipeline_garments.py)
PIPELINE_SHORT=(tests/app/test_pipeline.py)
SEWING=(tests/app/test_garmentcode_sewing.py)
# (wall times on this 2-core machine on a slow day, 2026-12-18, one thread each: pipeline
# 16.0 min, GarmentCode sewing 5.6, garments 3.6, app 5.4, collision 2.8, lab 3.4, physics
# 6.9: lane A 21.6, lane B 22.1)
# Clean clone 2026-12-18 afternoon: pipeline 12:23, GarmentCode sewing 4:29 (lane A 16.9 min);
# garments 2:39, app 3:57, lab 5:12, physics 5:51, collision 2:16 (lane B 20.0): collision
# moved to lane A.
# 2026-12-24: the physics group ran out of Taichi fields (a segfault in from_numpy) once the
# shear that follows the tension gave every preset's model three more fields: its forces and
# sewing tests are a group of their own. Clean clone that afternoon (a slow hour): pipeline
# 14:40, physics-forces-sewing 3:39, GarmentCode sewing 5:53 (lane A 24.2 min); garments
# 3:42, app 5:13, lab 7:55, physics 5:29, collision 3:14 (lane B 25.6; it was 28.3 with
# collision in lane A).
# Later that day, with Taichi's source-position texts memoised (app/compile_positions.py), the
# short pipeline runs in a group of their own compiling fast and the default dress run shared
# (a slow hour): pipeline 6:57, pipeline-short 2:30, physics-forces-sewing 2:52, GarmentCode
# sewing 5:17 (lane A 17.6 min); garments 3:54, app 3:48, lab 6:47, physics 4:20, collision
# 3:19 (lane B 22.1): collision moved to lane A (20.9 against 18.8).
PHYSICS_B=(tests/physics/forces tests/physics/test_sewing.py tests/physics/test_sewing_closure.py)
lane_a=(
    "pipeline|${GARMENT_RUNS[*]}"
    "pipeline-short|${PIPELINE_SHORT[*]}"
    "physics-forces-sewing|${PHYSICS_B[*]}"
    "collision|tests/physics/collision"
)
lane_b=(
    "garments|tests/garments"
    "app|tests/app $(printf -- '--ignore=%s ' "${GARMENT_RUNS[@]}" "${PIPELINE_SHORT[@]}" "${SEWING[@]}")"
    "lab|tests/physics/lab"
    "physics|tests/physics --ignore=tests/physics/collision --ignore=tests/physics/lab $(printf -- '--ignore=%s ' "${PHYSICS_B[@]}")"
)
# the GarmentCode sewing runs (lane A) when they exist
if [ -e "${SEWING[0]}" ]; then lane_a+=("garmentcode-sewing|${SEWING[*]}"); fi

# Groups whose garment runs were validated with fully optimised kernels compile as drapesim
# does (a chaotic run's outcome can depend on the last bit); the unit-test groups compile fast
# (tests/conftest.py), and so do the drapesim commands they start (DRAPESIM_FAST_COMPILE).
FULL_COMPILE=" pipeline garmentcode-sewing "

run_lane() {
    local name args mode ok=0
    for entry in "$@"; do
        name=${entry%%|*}
        args=${entry#*|}
        mode=fast
        if [[ "$FULL_COMPILE" == *" $name "* ]]; then mode=full; fi
        # shellcheck disable=SC2086  # the arguments are meant to split
        if DRAPESIM_TEST_COMPILE=$mode "$PY" -m pytest -q $args >"$LOGS/$name.log" 2>&1; then
            echo "ok" >"$LOGS/$name.status"
        else
            echo "FAILED" >"$LOGS/$name.status"; ok=1
        fi
        echo "== $name: $(cat "$LOGS/$name.status") ($(tail -n 1 "$LOGS/$name.log"))"
    done
    return $ok
}

run_lane "${lane_a[@]}" & pid_a=$!
run_lane "${lane_b[@]}" & pid_b=$!
status=0
wait $pid_a || status=1
wait $pid_b || status=1

for entry in "${lane_b[@]}" "${lane_a[@]}"; do
    name=${entry%%|*}
    echo; echo "======== pytest ${entry#*|}"
    cat "$LOGS/$name.log"
done
exit $status
