#!/usr/bin/env bash
# The training-settings study of docs/results-history.md ("Choosing the training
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
# The study outlives any one machine: each finished cell's small files
# (cell.json, eval.json, summary.json, config.textproto and curves.csv with
# every 10th update) are copied to STUDY_ARCHIVE (default docs/study, kept
# in git), and cells found there are restored into OUT and not run again.
#   scripts/study.sh [OUT]                      (default runs/study)
#   STUDY_REWARDS=adaptive STUDY_GRIDS=decay scripts/study.sh   a slice
#   STUDY_CELLS="0 2" scripts/study.sh          only those cell indices
set -euo pipefail
cd "$(dirname "$0")/.."
# Long runs: point CROWDRL_BIN at a copy of the binary, so that rebuilding
# build/ meanwhile does not pull it from under the running cells.
BIN=${CROWDRL_BIN:-${BUILD_DIR:-build}/cli/crowdrl}
OUT=${1:-runs/study}
STEPS=${STUDY_STEPS:-2000000}
REWARDS=${STUDY_REWARDS:-"crowdnav adaptive"}
GRIDS=${STUDY_GRIDS:-"decay const"}
ARCHIVE=${STUDY_ARCHIVE:-docs/study}

# restore GRID_DIR ARCHIVE_DIR: archived cells the grid directory lacks.
restore() {
  local cell
  [ -d "$2/cells" ] || return 0
  for cell in "$2"/cells/*/; do
    cell=$(basename "$cell")
    if [ ! -e "$1/cells/$cell/cell.json" ]; then
      mkdir -p "$1/cells/$cell"
      cp "$2/cells/$cell"/* "$1/cells/$cell/"
      echo "study: restored $1/cells/$cell from $2"
    fi
  done
}

# archive GRID_DIR ARCHIVE_DIR: the small files of every finished cell, and
# the grid's aggregate tables.
archive() {
  local dir cell f
  for dir in "$1"/cells/*/; do
    [ -e "$dir/cell.json" ] || continue
    cell=$(basename "$dir")
    [ -e "$2/cells/$cell/cell.json" ] && continue
    mkdir -p "$2/cells/$cell"
    for f in cell.json eval.json summary.json config.textproto; do
      if [ -e "$dir/$f" ]; then cp "$dir/$f" "$2/cells/$cell/"; fi
    done
    if [ -e "$dir/curves.csv" ]; then
      awk 'NR == 1 || (NR - 2) % 10 == 0 { print; last = NR } { line = $0 }
           END { if (NR != last) print line }' "$dir/curves.csv" > "$2/cells/$cell/curves.csv"
    fi
    echo "study: archived $cell in $2"
  done
  for f in grid.md grid.csv grid_cells.csv grid.txt; do
    if [ -e "$1/$f" ]; then cp "$1/$f" "$2/"; fi
  done
}
for reward in $REWARDS; do
  # The adaptive reward as in every later run: σ 8, λ 0.1 (the paper's
  # With Ours row) with CrowdNav++'s r_pred (Eq. 5 as printed learns to
  # collide; docs/results-history.md).
  case "$reward" in
    crowdnav) row=(--config=configs/paper/constvel_hhattn_crowdnav.textproto) ;;
    adaptive) row=(--config=configs/paper/constvel_hhattn_ours.textproto
                   --set reward.adaptive.pred_mode=crowdnav) ;;
    *) echo "study: unknown reward $reward (crowdnav, adaptive)" >&2; exit 2 ;;
  esac
  common=("${row[@]}" --set policy.kind=lite
          --set "ppo.total_env_steps=$STEPS" --set ppo.update_threads=2
          --param ppo.return_scaling=true,false --param ppo.entropy_coef=0,0.005
          --first_seed=425 --cases=500 --humans=20)
  for grid in $GRIDS; do
    case "$grid" in
      decay) args=(--set ppo.linear_lr_decay=true --param ppo.lr=3e-4); n=4 ;;
      const) args=(--param ppo.lr=1e-4,4e-5); n=8 ;;
      *) echo "study: unknown grid $grid (decay, const)" >&2; exit 2 ;;
    esac
    dir="$OUT/$reward/$grid"
    mkdir -p "$dir"
    restore "$dir" "$ARCHIVE/$reward/$grid"
    # One cell per grid call, so each is archived as soon as it is done.
    for i in ${STUDY_CELLS:-$(seq 0 $((n - 1)))}; do
      "$BIN" grid "${common[@]}" "${args[@]}" --cell="$i" --out="$dir"
      archive "$dir" "$ARCHIVE/$reward/$grid"
    done
  done
done
