#!/usr/bin/env bash
# The container image tried for real (docs/deploy.md, "Building the image"):
# builds it with scripts/image.sh (a Release build inside the image, ~40 min
# of 2 cores the first time), then, with real processes on loopback only:
#   1. `crowdrl --version` and `--help` inside the image, its entrypoint and
#      its non-root user;
#   2. a learner inside the image, its run directory on a host folder mounted
#      at /runs/test, with two actors outside it until the short run
#      finishes; its /metrics page read from the host while it runs;
#   3. a learner outside and one actor inside the image, to the end of a
#      short run.
# Exits 0 when all hold, 1 on the first failure (keeping its folder, with
# the logs), 77 when buildah is missing or not running as root (CTest: skip).
# Usage: scripts/image_test.sh [IMAGE]   (an IMAGE name skips the build)
# Env: CROWDRL_BIN  the binary of the processes outside (default build/cli/crowdrl)
set -euo pipefail
cd "$(dirname "$0")/.."
bin=$(realpath "${CROWDRL_BIN:-build/cli/crowdrl}")
if ! command -v buildah >/dev/null 2>&1 || [ "$(id -u)" -ne 0 ]; then
  echo "image_test: skipped: needs buildah and root (scripts/image.sh says what to install)"
  exit 77
fi
[ -x "$bin" ] || { echo "image_test: no binary at $bin (build first)" >&2; exit 1; }

t0=$SECONDS
image=${1:-}
if [ -z "$image" ]; then
  image=localhost/crowdrl:$(git describe --always --dirty 2>/dev/null || echo test)
  scripts/image.sh "$image"
fi
echo "image_test: image $image"

work=$(mktemp -d /tmp/crowdrl_test_image-XXXXXX)
chmod 0777 "$work"  # the image's user (uid 10001) writes its run directory here
containers=()
pids=()
finish() {
  local status=$?
  for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
  # What runs inside a container runs under `timeout`, which passes the
  # signal on to crowdrl.
  pkill -TERM -f '^timeout [0-9]+ crowdrl ' 2>/dev/null || true
  for c in "${containers[@]}"; do buildah rm "$c" >/dev/null 2>&1 || true; done
  if [ "$status" -eq 0 ]; then
    rm -rf "$work"
    echo "image_test: passed in $((SECONDS - t0)) s"
  else
    echo "image_test: FAILED; [  KEPT    ] $work" >&2
  fi
}
trap finish EXIT
fail() { echo "image_test: FAIL: $*" >&2; exit 1; }

new_container() {  # sets c (not in a $(...) subshell, so finish sees it)
  c=$(buildah from --quiet "$image")
  containers+=("$c")
}
# Runs crowdrl in a container with the host's loopback and $work at
# /runs/test; bounded by `timeout` inside the image.
in_image() {  # container, seconds, crowdrl args...
  local c=$1 seconds=$2
  shift 2
  buildah run --isolation chroot --network host --volume "$work:/runs/test" "$c" -- \
    timeout "$seconds" crowdrl "$@"
}
wait_for_file() {  # path, seconds
  local i
  for i in $(seq 1 $(($2 * 5))); do [ -s "$1" ] && return 0; sleep 0.2; done
  return 1
}
wait_pid() {  # pid, seconds, what: fails unless it exits 0 in time
  local i
  for i in $(seq 1 $(($2 * 5))); do
    if ! kill -0 "$1" 2>/dev/null; then
      wait "$1" || fail "$3 exited with status $?"
      return 0
    fi
    sleep 0.2
  done
  fail "$3 still running after $2 s"
}
check_run_dir() {  # dir, updates, what
  local rows
  [ -s "$1/curves.csv" ] || fail "$3: no curves.csv in $1"
  rows=$(($(wc -l <"$1/curves.csv") - 1))
  [ "$rows" -eq "$2" ] || fail "$3: curves.csv has $rows updates, want $2"
  ls "$1"/checkpoints/*.pt >/dev/null 2>&1 || fail "$3: no checkpoint in $1/checkpoints"
  [ -s "$1/summary.json" ] || fail "$3: no summary.json in $1"
}
# Short runs of the embedded default config: 480 env steps per update.
short_run=(--set checkpoint.every_updates=5 --set checkpoint.validate_every_updates=0)

# 1. The binary, entrypoint and user of the image.
t=$SECONDS
new_container
version=$(in_image "$c" 60 --version) || fail "crowdrl --version in the image"
echo "$version" | sed 's/^/image_test:   /'
echo "$version" | head -n1 | grep -Eq '^crowdrl [0-9]+\.[0-9]+\.[0-9]+ \([^)]+\)$' ||
  fail "crowdrl --version printed an unexpected first line"
echo "$version" | head -n1 | grep -q '(unknown)' && fail "the image does not know its commit"
echo "$version" | grep -q '^LibTorch ' || fail "crowdrl --version names no LibTorch"
in_image "$c" 60 --help | grep -q '^Commands:' || fail "crowdrl --help in the image"
in_image "$c" 60 train --help | grep -q -- '--run_dir' || fail "crowdrl train --help in the image"
uid=$(buildah run --isolation chroot "$c" -- id -u)
[ "$uid" = "10001" ] || fail "the image runs as uid $uid, want 10001"
entrypoint=$(buildah inspect --type image --format '{{.OCIv1.Config.Entrypoint}}' "$image")
[ "$entrypoint" = "[crowdrl]" ] || fail "entrypoint $entrypoint, want [crowdrl]"
in_image "$c" 60 config --config=/etc/crowdrl/configs/paper/constvel_hhattn_ours.textproto \
  --out=/dev/null || fail "the image's configs/paper do not load"
echo "image_test: 1. version, help, user 10001, entrypoint, configs: ok ($((SECONDS - t)) s)"

# 2. The learner inside, two actors outside.
t=$SECONDS
new_container
in_image "$c" 600 learner --listen=127.0.0.1:0 --run_dir=/runs/test/inside \
  --metrics_address=127.0.0.1:0 --set ppo.total_env_steps=4800 "${short_run[@]}" \
  >"$work/learner-inside.log" 2>&1 &
learner=$!
pids+=("$learner")
wait_for_file "$work/inside/learner.address" 120 ||
  fail "the learner in the image did not start (log: $work/learner-inside.log)"
wait_for_file "$work/inside/metrics.address" 30 || fail "the learner wrote no metrics.address"
metrics=$(curl -fsS --max-time 10 "http://$(cat "$work/inside/metrics.address")/metrics") ||
  fail "the learner's /metrics page is not reachable from the host"
grep -q '^crowdrl_learner_updates_total' <<<"$metrics" ||
  fail "the /metrics page has no crowdrl_learner_updates_total"
address=$(cat "$work/inside/learner.address")
actors=()
for i in 1 2; do
  "$bin" actor --learner="$address" --metrics_address= --out="$work/actor-$i.json" \
    >"$work/actor-outside-$i.log" 2>&1 &
  actors+=("$!")
  pids+=("$!")
done
wait_pid "$learner" 600 "the learner in the image"
for a in "${actors[@]}"; do wait_pid "$a" 60 "an actor outside the image"; done
check_run_dir "$work/inside" 10 "learner in the image"
owner=$(stat -c %u "$work/inside/curves.csv")
[ "$owner" = "10001" ] || fail "the run directory is owned by uid $owner, want 10001"
echo "image_test: 2. learner inside + 2 actors outside: 10 updates, /metrics read ($((SECONDS - t)) s)"

# 3. The learner outside, one actor inside.
t=$SECONDS
"$bin" learner --listen=127.0.0.1:0 --run_dir="$work/outside" --metrics_address= \
  --set ppo.num_envs=8 --set ppo.total_env_steps=1200 "${short_run[@]}" \
  >"$work/learner-outside.log" 2>&1 &
learner=$!
pids+=("$learner")
wait_for_file "$work/outside/learner.address" 60 || fail "the learner outside did not start"
new_container
in_image "$c" 600 actor --learner="$(cat "$work/outside/learner.address")" \
  --metrics_address= >"$work/actor-inside.log" 2>&1 &
actor=$!
pids+=("$actor")
wait_pid "$learner" 600 "the learner outside the image"
wait_pid "$actor" 60 "the actor in the image"
check_run_dir "$work/outside" 5 "actor in the image"
echo "image_test: 3. learner outside + actor inside: 5 updates ($((SECONDS - t)) s)"
