#!/usr/bin/env bash
# How env steps/s scale with actor processes x envs per actor on this machine
# (docs/deploy.md): `crowdrl bench train` in async mode for 1, 2, 4 actors x
# 8, 16, 32 envs each (ppo.num_envs = actors x envs, lite policy, 20 humans,
# the paper's PPO settings otherwise). Prints one Markdown table.
# Usage: scripts/bench_scaling.sh [STEPS] (env steps per measurement, default 48000)
set -euo pipefail
cd "$(dirname "$0")/.."
CROWDRL=${CROWDRL:-build/cli/crowdrl}
STEPS=${1:-48000}
echo "| mode | actors | envs/actor | env steps | updates | wall (s) | env steps/s (whole run) | env steps/s (steady) | dropped chunks |"
echo "|---|---|---|---|---|---|---|---|---|"
for actors in 1 2 4; do
  for envs in 8 16 32; do
    "$CROWDRL" bench train --modes=async --actors=$actors --steps="$STEPS" \
      --set ppo.num_envs=$((actors * envs)) 2>/dev/null | grep '^| async'
  done
done
