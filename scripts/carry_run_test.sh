#!/usr/bin/env bash
# Test of scripts/carry_run.sh with real `crowdrl train` processes on
# loopback: a short run packed, unpacked elsewhere and resumed there to a
# larger budget, next to the same resume of the original directory; a
# damaged bundle and a non-empty target refused. Removes what it made.
# Env: CROWDRL_BIN (default build/cli/crowdrl). Exit 0 pass, 1 fail.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=$(realpath "${CROWDRL_BIN:-build/cli/crowdrl}")
carry=scripts/carry_run.sh
work=$(mktemp -d /tmp/crowdrl_test_carry-XXXXXX)
trap 'rm -rf "$work"' EXIT
fail() {
  echo "carry_run_test: FAIL: $*" >&2
  exit 1
}

# 5 humans, 2 epochs, one actor: 480 env steps per update; checkpoints every 2.
train() {  # train RUN_DIR BUDGET [--resume]
  timeout 240 "$bin" train --actors=1 --skip_eval --run_dir="$1" --metrics_address= \
    --set env.human_num=5 --set ppo.epochs=2 --set "ppo.total_env_steps=$2" \
    --set checkpoint.every_updates=2 --set checkpoint.best_window=3 \
    --set checkpoint.validate_every_updates=0 "${@:3}" > "$1.log" 2>&1 ||
    fail "train $1 $2 exited $? ($(tail -n 3 "$1.log"))"
}
train "$work/a" 2400
scripts/run_finished.sh "$work/a" || fail "run_finished: a reached its budget"

"$carry" pack "$work/a" "$work/carry/a.tar.zst" || fail "pack"
newest=$(cd "$work/a/checkpoints" && ls ckpt-*.pt | sort | tail -n 1)
"$carry" list "$work/carry/a.tar.zst" > "$work/list.txt"
for f in config.textproto learner_state.txt curves.csv "checkpoints/$newest" \
         checkpoints/best.pt checkpoints/best.json actors/; do
  grep -q " $f" "$work/list.txt" || fail "bundle lacks $f"
done
if grep -q -e ' logs/' -e 'learner.lock' "$work/list.txt"; then fail "bundle holds logs or the lock"; fi

"$carry" unpack "$work/carry/a.tar.zst" "$work/b" || fail "unpack"
cmp "$work/a/checkpoints/$newest" "$work/b/checkpoints/$newest" || fail "checkpoint bytes differ"
cmp "$work/a/curves.csv" "$work/b/curves.csv" || fail "curves.csv differs"
[ ! -e "$work/b/MANIFEST.sha256" ] || fail "the manifest is left in the run directory"
if scripts/run_finished.sh "$work/b"; then fail "run_finished: b has no summary yet"; fi

# A summary below the budget (a stop signal writes one too) is not finished.
sed 's/total_env_steps: 2400/total_env_steps: 4800/' "$work/a/config.textproto" > "$work/cfg"
mkdir "$work/grown" && cp "$work/a/summary.json" "$work/grown/" && cp "$work/cfg" "$work/grown/config.textproto"
if scripts/run_finished.sh "$work/grown"; then fail "run_finished: a summary below the budget"; fi

# Resumed on "another machine" (another path), and the original in place.
train "$work/b" 4800 --resume
train "$work/a" 4800 --resume
grep -q "resuming from .*$newest: update 5" "$work/b.log" || fail "b did not resume at update 5"
for run in a b; do
  grep -q '"resumed": *true' "$work/$run/summary.json" || fail "$run: summary not resumed"
  grep -q '"updates": *10' "$work/$run/summary.json" || fail "$run: summary not at 10 updates"
  scripts/run_finished.sh "$work/$run" || fail "run_finished: $run reached 4800"
  rows=$(awk -F, 'NR > 1 { print $1 }' "$work/$run/curves.csv" | sort -un | wc -l)
  [ "$rows" -eq 10 ] || fail "$run: curves.csv has $rows distinct updates, not 10"
done

# Refusals: a target that is not empty, a bundle that does not match its manifest.
if "$carry" unpack "$work/carry/a.tar.zst" "$work/b" 2> "$work/err"; then fail "unpack over a run"; fi
grep -q "not empty" "$work/err" || fail "no reason for refusing a non-empty target"
zstd -q -dc "$work/carry/a.tar.zst" > "$work/x.tar"
mkdir "$work/x" && tar -C "$work/x" -xf "$work/x.tar"
printf 'damaged' >> "$work/x/curves.csv"
tar -C "$work/x" -cf - . | zstd -q -o "$work/carry/damaged.tar.zst"
if "$carry" unpack "$work/carry/damaged.tar.zst" "$work/c" 2> "$work/err"; then fail "unpacked a damaged bundle"; fi
grep -q "damaged" "$work/err" || fail "no reason for refusing a damaged bundle"
[ ! -e "$work/c" ] || fail "a refused unpack left $work/c behind"
if "$carry" pack "$work/nothing" "$work/carry/n.tar.zst" 2>/dev/null; then fail "packed a directory with no checkpoints"; fi
echo "carry_run_test: 1 passed, 0 failed"
