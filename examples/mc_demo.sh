#!/usr/bin/env bash
# Morphological computation across the control hierarchy (README section
# "Morphological computation"). Five runs of the 6-cell array driving the vibrating rod
# (examples/mc_load.cell), each with both groups broadcast at one probability p; then MC_W
# and MC_A with the action taken at three levels: the six cell inputs, the two group
# commands, and the broadcast probability p. World W = (rod position, rod velocity),
# W' = W LAG samples (10 ms each) later (default LAG=3: 30 ms, as in the README).
#
#   examples/mc_demo.sh [OUT_DIR]        (needs `cargo build --release`)
set -euo pipefail
cd "$(dirname "$0")/.."
CELLC=${CELLC:-target/release/cellc}
OUT=${1:-target/mc_demo}
T_END=${T_END:-40}
LAG=${LAG:-3}
mkdir -p "$OUT"
runs=()
for p in 0.1 0.3 0.5 0.7 0.9; do
    f="$OUT/rod_p$p.csv"
    "$CELLC" simulate examples/mc_load.cell --model Rod --t-end "$T_END" --dt 1e-3 --every 10 \
        --all-inputs "broadcast($p, 20, 1)" --controls --out "$f"
    runs+=("$f")
done
cells='cell_input[1],cell_input[2],cell_input[3],cell_input[4],cell_input[5],cell_input[6]'
printf '%-12s %-13s %8s %8s %8s %8s\n' level estimator MC_W MC_A MC_W/log MC_A_eq3
for level in cells groups probability; do
    case $level in
        cells) action=$cells ;;
        groups) action='act.g1,act.g2' ;;
        probability) action='p[act.g1]' ;;
    esac
    for est in "binning --bins 4" "binning --bins 8" "binning --bins 16" "knn --k 2" "knn --k 4" "knn --k 8"; do
        # shellcheck disable=SC2086
        "$CELLC" mc "${runs[@]}" --world x,v --action "$action" --lag "$LAG" --method $est --format json |
            python3 -c 'import json,sys; v=json.load(sys.stdin); print("%-12s %-13s %8.3f %8.3f %8.3f %8.3f" % (sys.argv[1], sys.argv[2], v["mc_w_bits"], v["mc_a_bits"], v["mc_w_normalised"], v["mc_a_normalised"]))' "$level" "$est"
    done
done
