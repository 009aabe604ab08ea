#!/usr/bin/env bash
# scripts/run_finished.sh RUN_DIR: exit 0 when the training run in RUN_DIR
# reached its budget (summary.json's env_steps >= config.textproto's
# ppo.total_env_steps), 1 otherwise. summary.json alone does not say so: a
# run stopped by a signal writes one too, with status "ok" and fewer env
# steps, and must be resumed (--resume), not evaluated.
set -euo pipefail
[ "$#" -eq 1 ] || { echo "usage: scripts/run_finished.sh RUN_DIR" >&2; exit 2; }
summary=$1/summary.json config=$1/config.textproto
[ -f "$summary" ] && [ -f "$config" ] || exit 1
steps=$(grep -o '"env_steps": *[0-9.eE+]*' "$summary" | head -n 1 | sed 's/.*: *//')
budget=$(awk '$1 == "total_env_steps:" { print $2; exit }' "$config")
[ -n "$steps" ] && [ -n "$budget" ] || exit 1
awk -v s="$steps" -v b="$budget" 'BEGIN { exit !(s + 0 >= b + 0) }'
