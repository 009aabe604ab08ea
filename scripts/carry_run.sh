#!/usr/bin/env bash
# scripts/carry_run.sh: carry an unfinished training run to another machine.
#
#   scripts/carry_run.sh pack RUN_DIR BUNDLE     what --resume needs, in one file
#   scripts/carry_run.sh unpack BUNDLE RUN_DIR   a run directory to --resume, checked
#   scripts/carry_run.sh list BUNDLE             what a bundle holds
#
# The bundle (a zstd-compressed tar) holds exactly what `crowdrl train
# --resume` reads: config.textproto, learner_state.txt (policy-version high
# mark, seed leases), curves.csv, validation.csv, the actors' reports, the
# newest checkpoint (weights, Adam state, RNG, counters) and best.pt /
# best.json, plus MANIFEST.sha256 over all of them. Older checkpoints, logs
# and the lock are left behind. Sizes: a checkpoint and best.pt's weights,
# compressed little (floats): 35 MB for the `crowdnav` network (measured),
# a few MB for `lite`. docs/development.md ("Long runs across machines") says where a bundle is kept and when one is made at all.
#
# unpack refuses a RUN_DIR that exists and is not empty, and a bundle whose
# files do not match its manifest (nothing is left behind then). Exit codes:
# 0 done, 1 failed, 2 usage.
set -euo pipefail

usage() {
  echo "usage: scripts/carry_run.sh pack RUN_DIR BUNDLE | unpack BUNDLE RUN_DIR | list BUNDLE" >&2
  exit 2
}
die() {
  echo "carry_run: $*" >&2
  exit 1
}
command -v zstd >/dev/null 2>&1 || die "needs zstd (apt-get install zstd)"

pack() {
  local run=$1 bundle=$2
  [ -d "$run/checkpoints" ] || die "$run has no checkpoints/ (nothing to resume from)"
  if "$(dirname "$0")/run_finished.sh" "$run"; then
    echo "carry_run: note: $run reached its budget; archive its result files" \
         "with scripts/archive_run.sh instead unless it is to be evaluated elsewhere" >&2
  fi
  local newest
  newest=$(cd "$run/checkpoints" && ls ckpt-*.pt 2>/dev/null | sort | tail -n 1)
  [ -n "$newest" ] || die "$run/checkpoints holds no ckpt-*.pt"
  local files=(checkpoints/"$newest")
  for f in config.textproto learner_state.txt curves.csv validation.csv \
           checkpoints/best.pt checkpoints/best.json; do
    if [ -e "$run/$f" ]; then files+=("$f"); fi
  done
  [ -e "$run/config.textproto" ] || die "$run has no config.textproto"
  local a
  for a in "$run"/actors/*.json; do
    if [ -e "$a" ]; then files+=("actors/$(basename "$a")"); fi
  done
  (cd "$run" && sha256sum "${files[@]}") > "$run/MANIFEST.sha256"
  mkdir -p "$(dirname "$bundle")"
  local tmp="$bundle.tmp.$$"
  tar -C "$run" -cf - MANIFEST.sha256 "${files[@]}" | zstd -q -10 -o "$tmp"
  rm -f "$run/MANIFEST.sha256"
  mv -f "$tmp" "$bundle"
  local update
  update=$((10#${newest//[^0-9]/}))
  echo "carry_run: packed $run (update $update, ${#files[@]} files) into $bundle" \
       "($(du -h "$bundle" | cut -f1))"
}

unpack() {
  local bundle=$1 run=$2
  [ -f "$bundle" ] || die "no bundle $bundle"
  if [ -d "$run" ] && [ -n "$(ls -A "$run")" ]; then
    die "$run exists and is not empty; unpack into a new directory"
  fi
  local made=0
  [ -d "$run" ] || made=1
  mkdir -p "$run"
  if ! zstd -q -dc "$bundle" | tar -C "$run" -xf - ||
     ! (cd "$run" && sha256sum --quiet -c MANIFEST.sha256); then
    if [ "$made" -eq 1 ]; then rm -rf "$run"; else find "$run" -mindepth 1 -delete; fi
    die "$bundle is damaged (unreadable, or its files do not match MANIFEST.sha256)"
  fi
  rm -f "$run/MANIFEST.sha256"
  echo "carry_run: unpacked $bundle into $run; continue with:" \
       "crowdrl train --resume --run_dir=$run"
}

[ "$#" -ge 1 ] || usage
case "$1" in
  pack) [ "$#" -eq 3 ] || usage; pack "$2" "$3" ;;
  unpack) [ "$#" -eq 3 ] || usage; unpack "$2" "$3" ;;
  list) [ "$#" -eq 2 ] || usage; zstd -q -dc "$2" | tar -tvf - ;;
  *) usage ;;
esac
