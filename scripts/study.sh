#!/usr/bin/env bash
# The training-settings study of docs/results.md ("Choosing the training
# settings"), run with `crowdrl grid` as a user would: the `lite` policy at
# 20 humans with the const_vel predictor, one seed per cell, STUDY_STEPS env
# steps per cell (default 2,000,000), each cell's best checkpoint evaluated
# on 500 *validation* cases (seeds 425 + k, never the test cases 1425 + k).
# Per reward (crowdnav first, then adaptive) two grids:
#   decay  lr 3e-4 falling linearly to 0 over the cell's budget       4 cells
#   const  constant lr 1e-4 and the paper's 4e-5                      8 cells
# each crossed with entropy_coef {0, 0.005} and return_scaling {on, off}:
# 24 cells in all. Resumable: run it again and finished cells are skipped,
# interrupted ones continue from their newest checkpoint.
#   scripts/study.sh [OUT]                      (default runs/study)
#   STUDY_REWARDS=adaptive STUDY_GRIDS=decay scripts/study.sh   a slice
set -euo pipefail
cd "$(dirname "$0")/.."
# Long runs: point CROWDRL_BIN at a copy of the binary, so that rebuilding
# build/ meanwhile does not pull it from under the running cells.
BIN=${CROWDRL_BIN:-${BUILD_DIR:-build}/cli/crowdrl}
OUT=${1:-runs/study}
STEPS=${STUDY_STEPS:-2000000}
REWARDS=${STUDY_REWARDS:-"crowdnav adaptive"}
GRIDS=${STUDY_GRIDS:-"decay const"}
for reward in $REWARDS; do
  # The adaptive reward as in every later run: σ 8, λ 0.1 (the paper's
  # With Ours row) with CrowdNav++'s r_pred (Eq. 5 as printed learns to
  # collide; docs/results.md).
  case "$reward" in
    crowdnav) row=(--config=configs/paper/constvel_hhattn_crowdnav.textproto) ;;
    adaptive) row=(--config=configs/paper/constvel_hhattn_ours.textproto
                   --set reward.adaptive.pred_mode=crowdnav) ;;
    *) echo "study: unknown reward $reward (crowdnav, adaptive)" >&2; exit 2 ;;
  esac
  common=("${row[@]}" --set policy.kind=lite
          --set "ppo.total_env_steps=$STEPS" --set ppo.update_threads=1
          --param ppo.return_scaling=true,false --param ppo.entropy_coef=0,0.005
          --first_seed=425 --cases=500 --humans=20)
  for grid in $GRIDS; do
    case "$grid" in
      decay) "$BIN" grid "${common[@]}" --set ppo.linear_lr_decay=true \
               --param ppo.lr=3e-4 --out="$OUT/$reward/decay" ;;
      const) "$BIN" grid "${common[@]}" \
               --param ppo.lr=1e-4,4e-5 --out="$OUT/$reward/const" ;;
      *) echo "study: unknown grid $grid (decay, const)" >&2; exit 2 ;;
    esac
  done
done
