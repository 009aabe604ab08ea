#!/usr/bin/env bash
# A bounded soak of the distributed run (docs/reliability.md, "Long runs"):
# one learner (async mode, ppo.num_envs = ACTORS x 8 envs, checkpoints every
# 30 s) and ACTORS actor processes
# on loopback for SECONDS, sampling every process's resident memory (VmRSS),
# open file descriptors and threads every 10 s into soak.csv. After the
# warm-up (the first quarter, at least 60 s) the mean of the last quarter is
# compared with the mean of the second quarter; the soak fails when a
# process's RSS grew by more than 10 % + 16 MiB, its descriptors by more than
# 4, or the run stopped making updates.
# Usage: scripts/soak.sh [SECONDS=600] [ACTORS=4] [OUT_DIR]
#   (builds first; OUT_DIR defaults to a new directory under /tmp)
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-600}
actors=${2:-4}
out=${3:-$(mktemp -d /tmp/crowdrl-soak-XXXXXX)}
if [ "$seconds" -lt 120 ]; then echo "soak: SECONDS must be >= 120" >&2; exit 2; fi
bin=${CROWDRL_BIN:-build/cli/crowdrl}
if [ -z "${CROWDRL_BIN:-}" ]; then scripts/setup.sh >/dev/null; fi
mkdir -p "$out"
run="$out/run"
rm -rf "$run"

pids=()
cleanup() {
  for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
}
trap cleanup EXIT

"$bin" learner --listen=127.0.0.1:0 --run_dir="$run" --metrics_address= \
  --set distributed.mode=async --set ppo.total_env_steps=1000000000 \
  --set distributed.envs_per_actor=8 --set ppo.num_envs=$((8 * actors)) \
  --set checkpoint.every_seconds=30 --set checkpoint.every_updates=0 \
  --set checkpoint.keep_last=2 >"$out/learner.log" 2>&1 &
learner=$!
pids+=("$learner")
for _ in $(seq 1 300); do [ -s "$run/learner.address" ] && break; sleep 0.2; done
[ -s "$run/learner.address" ] || { echo "soak: the learner did not start" >&2; cat "$out/learner.log" >&2; exit 1; }
address=$(cat "$run/learner.address")
for i in $(seq 1 "$actors"); do
  "$bin" actor --learner="$address" --metrics_address= --out="$out/actor-$i.json" \
    >"$out/actor-$i.log" 2>&1 &
  pids+=("$!")
done
echo "soak: learner $learner and $actors actors on $address for $seconds s; samples in $out/soak.csv"

sample() {  # t name pid
  local status="/proc/$3/status"
  [ -r "$status" ] || return 0
  local rss threads fds
  rss=$(awk '/^VmRSS:/ {print $2}' "$status")
  threads=$(awk '/^Threads:/ {print $2}' "$status")
  fds=$(ls "/proc/$3/fd" 2>/dev/null | wc -l)
  echo "$1,$2,$rss,$fds,$threads" >>"$out/soak.csv"
}
echo "t_s,process,rss_kib,fds,threads" >"$out/soak.csv"
start=$(date +%s)
while :; do
  t=$(( $(date +%s) - start ))
  sample "$t" learner "$learner"
  for i in $(seq 1 "$actors"); do sample "$t" "actor-$i" "${pids[$i]}"; done
  kill -0 "$learner" 2>/dev/null || { echo "soak: the learner died" >&2; tail -20 "$out/learner.log" >&2; exit 1; }
  [ "$t" -ge "$seconds" ] && break
  sleep 10
done
updates_at_end=$(grep -c . "$run/curves.csv" || true)

kill -TERM "$learner"
wait "$learner" || { echo "soak: the learner exited with an error" >&2; tail -20 "$out/learner.log" >&2; exit 1; }
for i in $(seq 1 "$actors"); do
  p=${pids[$i]}
  kill -TERM "$p" 2>/dev/null || true
  wait "$p" || { echo "soak: actor $i exited with an error" >&2; tail -20 "$out/actor-$i.log" >&2; exit 1; }
done
pids=()

# Second quarter vs last quarter, per process.
awk -F, -v total="$seconds" -v updates="$((updates_at_end - 1))" '
  NR == 1 { next }
  {
    q = $1 / total;
    if (q >= 0.25 && q < 0.5) { a_rss[$2] += $3; a_fd[$2] += $4; a_n[$2]++ }
    if (q >= 0.75) { b_rss[$2] += $3; b_fd[$2] += $4; b_n[$2]++ }
    if (!($2 in max_rss) || $3 > max_rss[$2]) max_rss[$2] = $3
  }
  END {
    bad = 0
    printf "%-10s %14s %14s %10s %10s %10s %12s\n", "process", "RSS Q2 (MiB)", "RSS Q4 (MiB)",
           "growth", "FDs Q2", "FDs Q4", "max (MiB)"
    for (p in a_n) {
      if (!(p in b_n)) continue
      r1 = a_rss[p] / a_n[p] / 1024; r2 = b_rss[p] / b_n[p] / 1024
      f1 = a_fd[p] / a_n[p]; f2 = b_fd[p] / b_n[p]
      flag = ""
      if (r2 > r1 * 1.10 + 16) { flag = " RSS GREW"; bad = 1 }
      if (f2 > f1 + 4) { flag = flag " FDS GREW"; bad = 1 }
      printf "%-10s %14.1f %14.1f %+9.1f%% %10.1f %10.1f %12.1f%s\n", p, r1, r2,
             100 * (r2 - r1) / r1, f1, f2, max_rss[p] / 1024, flag
    }
    printf "updates: %d\n", updates
    if (updates < 1) { print "soak: no updates"; bad = 1 }
    exit bad
  }' "$out/soak.csv" | tee "$out/soak.txt"
echo "soak: passed; $out/soak.csv, $out/soak.txt"
