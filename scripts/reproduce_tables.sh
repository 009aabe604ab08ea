#!/usr/bin/env bash
# Regenerates docs/results.md's current Tables 1 and 2: Const vel + HH Attn
# with the `crowdnav` reward and With Ours (the adaptive reward), and GST +
# HH Attn with both rewards (crowdrl's GST predictor), 2 seeds each,
# 10 M env steps per run with the recipes in configs/crowdrl/, each run's
# best checkpoint evaluated on the 500 test cases, across crowd sizes
# (10-30 humans) and on the 500 validation cases; then `crowdrl report` of
# the runs beside the paper and CrowdNav++'s own training curve.
# About 5-11 hours on 2 cores (38-85 min per run, 8 runs). Every step is skipped when
# its output exists and an interrupted run resumes, so run it again to
# continue. Usage: scripts/reproduce_tables.sh [OUT_DIR] (default
# runs/tables); SEEDS="0 1" and ROWS (recipe names, configs/crowdrl/ROW_10m,
# default the four shipped rows: constvel_hhattn_crowdnav constvel_hhattn_ours
# gst_hhattn_crowdnav gst_hhattn_ours; also truth_hhattn_crowdnav,
# truth_hhattn_ours, tgrf_gst_hhattn, dsrnn_crowdnav, dsrnn_ours)
# choose a slice. Runs from the repository's root, where the GST recipes
# find models/predictor/gst.pt.
set -euo pipefail
cd "$(dirname "$0")/.."
CROWDRL=${CROWDRL:-build/cli/crowdrl}
OUT=${1:-runs/tables}
SEEDS=${SEEDS:-"0 1"}
ROWS=${ROWS:-"constvel_hhattn_crowdnav constvel_hhattn_ours gst_hhattn_crowdnav gst_hhattn_ours"}
REFERENCE=${REFERENCE:-../shared/reference/crowdnav_training_curve_rand.csv}
mkdir -p "$OUT"
runs=()
for row in $ROWS; do
  recipe=configs/crowdrl/${row}_10m.textproto
  if [ ! -f "$recipe" ]; then
    echo "reproduce_tables: no recipe $recipe (ROWS: the names in configs/crowdrl/ before _10m.textproto)" >&2
    exit 2
  fi
  for seed in $SEEDS; do
    run="$OUT/${row}_s$seed"
    runs+=("$run")
    if ! scripts/run_finished.sh "$run"; then  # a stopped run has a summary too
      if [ -d "$run/checkpoints" ]; then
        "$CROWDRL" train --resume --run_dir="$run" --skip_eval
      else
        "$CROWDRL" train --config="$recipe" --set seed="$seed" --run_dir="$run" --skip_eval
      fi
    fi
    # The run directory's best checkpoint (best.pt, chosen on validation cases).
    [ -f "$run/eval.json" ] || "$CROWDRL" eval --checkpoint="$run" --cases=500 --out="$run/eval.json"
    [ -f "$run/density.json" ] ||
      "$CROWDRL" eval --checkpoint="$run" --humans=10,15,20,25,30 --cases=500 --out="$run/density.json" \
        --episodes_out="$run/episodes.csv"
    [ -f "$run/validation500.json" ] ||
      "$CROWDRL" eval --checkpoint="$run" --first_seed=425 --cases=500 --out="$run/validation500.json"
    [ -f "$run/eval_crowdnav.json" ] ||
      "$CROWDRL" eval --checkpoint="$run" --protocol=crowdnav --out="$run/eval_crowdnav.json"
  done
done
reference=()
if [ -f "$REFERENCE" ]; then reference=(--reference="$REFERENCE"); fi
"$CROWDRL" report --runs="$(IFS=,; echo "${runs[*]}")" "${reference[@]}" --render_episodes=0 \
  --out="$OUT/report.md"
echo "reproduce_tables: done; Tables 1 and 2 (mean ± sd over seeds) in $OUT/report.md," \
  "curves in $OUT/report_files/curves.svg"
