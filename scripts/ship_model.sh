#!/usr/bin/env bash
# Packages a trained run as a shipped model under models/<row>/: the best
# checkpoint (weights only, checkpoints/best.pt + best.json), the run's
# config, its validation.csv when it validated during training, its curves thinned to every 20th update, and its evaluation on the
# 500 test cases at the run's crowd size (eval.json) and across crowd sizes
# (density.json), on the 500 validation cases (validation500.json) and with
# CrowdNav++'s test protocol (eval_crowdnav.json). `crowdrl eval --checkpoint=models/<row>` and
# `crowdrl render episode --checkpoint=models/<row>` then work on a fresh clone.
# Usage: scripts/ship_model.sh RUN_DIR models/<row> [--set path=value ...]
# The --set assignments change the shipped copy's config (crowdrl export), for
# paths of the training machine: for instance
#   --set env.predictor_model=models/predictor/gst.pt --set policy.init_checkpoint=
set -euo pipefail
cd "$(dirname "$0")/.."
if [ $# -lt 2 ]; then
  echo "usage: $0 RUN_DIR models/<row> [--set path=value ...]" >&2
  exit 2
fi
RUN=$1
DEST=$2
shift 2
CROWDRL=${CROWDRL:-build/cli/crowdrl}
for f in checkpoints/best.pt checkpoints/best.json config.textproto curves.csv; do
  if [ ! -f "$RUN/$f" ]; then
    echo "ship_model: $RUN/$f is missing (is $RUN a finished training run?)" >&2
    exit 1
  fi
done
mkdir -p "$DEST/checkpoints"
cp "$RUN/checkpoints/best.json" "$DEST/checkpoints/"
if [ $# -eq 0 ]; then
  cp "$RUN/checkpoints/best.pt" "$DEST/checkpoints/"
  cp "$RUN/config.textproto" "$DEST/config.textproto"
else
  "$CROWDRL" export --checkpoint="$RUN/checkpoints/best.pt" --out="$DEST/checkpoints/best.pt" "$@"
  "$CROWDRL" config --config="$RUN/config.textproto" "$@" --out="$DEST/config.textproto"
fi
# The validation record that chose best.pt (checkpoint.validate_every_updates).
if [ -f "$RUN/validation.csv" ]; then cp "$RUN/validation.csv" "$DEST/validation.csv"; fi
# Every 20th update (and the last): a few hundred kB instead of megabytes.
awk 'NR == 1 || (NR - 2) % 20 == 0 { print; last = ""; next } { last = $0 } END { if (last != "") print last }' \
  "$RUN/curves.csv" > "$DEST/curves.csv"
echo "ship_model: evaluating $DEST on the 500 test cases"
"$CROWDRL" eval --checkpoint="$DEST" --cases=500 --out="$DEST/eval.json"
echo "ship_model: density sweep (10-30 humans, 500 cases each)"
"$CROWDRL" eval --checkpoint="$DEST" --humans=10,15,20,25,30 --cases=500 --out="$DEST/density.json" \
  --episodes_out="$DEST/episodes.csv"
echo "ship_model: the 500 validation cases and CrowdNav++'s test protocol"
"$CROWDRL" eval --checkpoint="$DEST" --first_seed=425 --cases=500 --out="$DEST/validation500.json"
"$CROWDRL" eval --checkpoint="$DEST" --protocol=crowdnav --out="$DEST/eval_crowdnav.json"
du -sh "$DEST"
