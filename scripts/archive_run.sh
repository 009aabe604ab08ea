#!/usr/bin/env bash
# scripts/archive_run.sh RUN_DIR DEST: the small result files of a finished
# training run, copied into DEST (in the repository, where documents quote
# them): config.textproto, summary.json, validation.csv, the evaluations
# (eval.json, density.json, validation500.json, eval_validation.json,
# eval_crowdnav.json, episodes.csv) and
# curves.csv with every 10th update and the last (the run's own file has
# every update). Checkpoints are not copied. Files missing in RUN_DIR are
# skipped; the run's learner log goes along as train.log when it is given as
# a third argument.
set -euo pipefail
if [ "$#" -lt 2 ] || [ ! -d "$1" ]; then
  echo "usage: scripts/archive_run.sh RUN_DIR DEST [TRAIN_LOG]" >&2
  exit 2
fi
run=$1 dest=$2
mkdir -p "$dest"
for f in config.textproto summary.json validation.csv eval.json density.json validation500.json \
         eval_validation.json eval_crowdnav.json episodes.csv; do
  if [ -e "$run/$f" ]; then cp "$run/$f" "$dest/"; fi
done
if [ -e "$run/curves.csv" ]; then
  awk 'NR == 1 || (NR - 2) % 10 == 0 { print; last = NR } { line = $0 }
       END { if (NR != last) print line }' "$run/curves.csv" > "$dest/curves.csv"
fi
if [ "$#" -ge 3 ] && [ -e "$3" ]; then
  # Without the progress lines (one every few seconds).
  grep -v '^crowdrl train: [0-9,]*/' "$3" > "$dest/train.log" || true
fi
echo "archive_run: $run -> $dest"
