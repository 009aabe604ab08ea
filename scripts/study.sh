#!/usr/bin/env bash
# The training-settings study of docs/results.md ("Choosing the training
# settings"), run with `crowdrl grid` as a user would: the `lite` policy at
# 20 humans with the const_vel predictor, both rewards, one seed per cell,
# STUDY_STEPS env steps per cell (default 2,000,000), each cell's best
# checkpoint evaluated on 500 *validation* cases (seeds 425 + k, never the
# test cases 1425 + k). Resumable: run it again and finished cells are
# skipped, interrupted ones continue from their newest checkpoint.
#   scripts/study.sh [OUT]            (default runs/study)
#   STUDY_GRIDS="decay" scripts/study.sh   only the grid with lr decay
set -euo pipefail
cd "$(dirname "$0")/.."
# Long runs: point CROWDRL_BIN at a copy of the binary, so that rebuilding
# build/ meanwhile does not pull it from under the running cells.
BIN=${CROWDRL_BIN:-${BUILD_DIR:-build}/cli/crowdrl}
OUT=${1:-runs/study}
STEPS=${STUDY_STEPS:-2000000}
GRIDS=${STUDY_GRIDS:-"decay const"}
common=(--config=configs/paper/constvel_hhattn_crowdnav.textproto
        --set policy.kind=lite --set "ppo.total_env_steps=$STEPS" --set ppo.update_threads=1
        --first_seed=425 --cases=500 --humans=20)
# The first --param turns slowest: the crowdnav reward with return scaling
# runs first.
for grid in $GRIDS; do
  case "$grid" in
    decay)  # lr 1e-3 and 3e-4, falling linearly to 0 over the cell's budget: 16 cells
      "$BIN" grid "${common[@]}" --set ppo.linear_lr_decay=true \
        --param reward.kind=crowdnav,adaptive --param ppo.return_scaling=true,false \
        --param ppo.lr=1e-3,3e-4 --param ppo.entropy_coef=0,0.005 --out="$OUT/decay" ;;
    const)  # constant lr 1e-4 and the paper's 4e-5: 16 cells
      "$BIN" grid "${common[@]}" \
        --param reward.kind=crowdnav,adaptive --param ppo.return_scaling=true,false \
        --param ppo.lr=1e-4,4e-5 --param ppo.entropy_coef=0,0.005 --out="$OUT/const" ;;
    *) echo "study: unknown grid $grid (decay, const)" >&2; exit 2 ;;
  esac
done
