#!/usr/bin/env bash
# The main job (README command 1): set up, build, then run it on the embedded
# default config. Until distributed training lands (issue "The distributed
# actor-learner"), the main job is the simulator demo: the ORCA robot baseline
# evaluated on 500 test cases at 10/20/30 humans, one recorded episode, and the
# env throughput benchmark. Output goes to runs/demo/.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
BIN=${BUILD_DIR:-build}/cli/crowdrl
OUT=runs/demo
mkdir -p "$OUT"
"$BIN" config > "$OUT/config.textproto"
echo
echo "== ORCA robot baseline, 500 test cases per crowd size =="
"$BIN" eval --robot_policy=orca --cases=500 --humans=10,20,30 --out="$OUT/eval_orca.json"
echo
echo "== One episode (seed 1425, ORCA robot) =="
"$BIN" sim rollout --seed=1425 --robot_policy=orca --out="$OUT/rollout_1425.jsonl"
echo
echo "== Env steps per second, one thread =="
"$BIN" bench env --humans=10,20,30 --predictor=const_vel --seconds=2
"$BIN" bench env --humans=20 --predictor=truth --seconds=2
echo
echo "Results in $OUT/ (config.textproto, eval_orca.json, rollout_1425.jsonl)."
