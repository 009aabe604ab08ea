#!/usr/bin/env bash
# The main job (README command 1): set up, build, then train on the embedded
# default config with `crowdrl train` (one learner + 2 actor processes on
# loopback, 96,000 env steps of the lite policy at 20 humans), evaluate the
# final checkpoint on the 500 held-out test cases and print the metrics table.
# Extra arguments go to `crowdrl train`, e.g. scripts/run.sh --actors=1
# --set ppo.total_env_steps=200000. Output: runs/train-<UTC time>/.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
BIN=${BUILD_DIR:-build}/cli/crowdrl
"$BIN" train --eval_untrained "$@"
