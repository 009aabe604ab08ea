#!/usr/bin/env bash
# Regenerates every number and figure of docs/results-history.md (reduced budgets; about
# 2.5 hours on 2 cores). Usage: scripts/reproduce_results.sh [OUT_DIR]
# (default runs/results). Needs a built crowdrl (scripts/setup.sh builds it).
# Each step is skipped when its output exists, so an interrupted run continues.
set -euo pipefail
cd "$(dirname "$0")/.."
CROWDRL=${CROWDRL:-build/cli/crowdrl}
OUT=${1:-runs/results}
mkdir -p "$OUT" docs/figures
# The budget knobs (configs/paper/*.textproto headers): the small HH Attn
# network, a larger learning rate, 1 M env steps instead of 20 M.
KNOBS=(--set policy.kind=lite --set ppo.lr=3e-4)

# Table 1: Const vel + HH Attn with the crowdnav reward and with ours, 2 seeds.
for cfg in constvel_hhattn_crowdnav constvel_hhattn_ours; do
  for seed in 1 2; do
    run="$OUT/t1/constvel_${cfg#constvel_hhattn_}_s$seed"
    [ -f "$run/eval.json" ] && continue
    if ls "$run"/checkpoints/ckpt-*.pt >/dev/null 2>&1; then
      start=(--resume)  # continue an interrupted run with its stored config
    else
      start=(--config=configs/paper/$cfg.textproto)
    fi
    "$CROWDRL" train "${start[@]}" "${KNOBS[@]}" \
      --set ppo.total_env_steps=1000000 --set seed=$seed --run_dir="$run"
  done
done

# Table 2: the density sweep of those checkpoints.
for run in "$OUT"/t1/*; do
  [ -f "$run/density.json" ] && continue
  ckpt=$(ls "$run"/checkpoints/ckpt-*.pt | tail -1)
  "$CROWDRL" eval --checkpoint="$ckpt" --humans=10,15,20,25,30 --cases=500 --out="$run/density.json"
done

# Three times longer: copies of the seed-1 runs continued to 3 M env steps.
for name in constvel_crowdnav_s1 constvel_ours_s1; do
  long="$OUT/long/${name}_3M"
  [ -f "$long/density.json" ] && continue
  if [ ! -d "$long" ]; then
    mkdir -p "$OUT/long" && cp -r "$OUT/t1/$name" "$long"
    rm -f "$long/eval.json" "$long/density.json"
  fi
  "$CROWDRL" train --resume --run_dir="$long" --set ppo.total_env_steps=3000000
  ckpt=$(ls "$long"/checkpoints/ckpt-*.pt | tail -1)
  "$CROWDRL" eval --checkpoint="$ckpt" --humans=10,15,20,25,30 --cases=500 --out="$long/density.json"
done

# Table 3: the sigma x lambda grid, 400,000 env steps per cell, 200 test cases.
"$CROWDRL" grid --config=configs/paper/constvel_hhattn_ours.textproto "${KNOBS[@]}" \
  --set ppo.total_env_steps=400000 --set seed=1 \
  --param=reward.adaptive.sigma=2,6,8,10 --param=reward.adaptive.decay_rate=0.005,0.05,0.1,0.2 \
  --cases=200 --out="$OUT/grid_sigma_lambda"

# Figures.
"$CROWDRL" render risk --seed=1425 --step=20 --out=docs/figures/risk_field_sigma.svg
crowdnav=$(ls "$OUT"/t1/constvel_crowdnav_s1/checkpoints/ckpt-*.pt | tail -1)
ours=$(ls "$OUT"/t1/constvel_ours_s1/checkpoints/ckpt-*.pt | tail -1)
"$CROWDRL" render episode --checkpoint="$crowdnav" --seed=1430 --animate=false \
  --out=docs/figures/episode_crowdnav_s1_seed1430.svg
"$CROWDRL" render episode --checkpoint="$crowdnav" --seed=1430 \
  --out=docs/figures/episode_crowdnav_s1_seed1430_animated.svg
"$CROWDRL" render episode --checkpoint="$ours" --seed=1430 --animate=false \
  --out=docs/figures/episode_ours_s1_seed1430.svg
"$CROWDRL" report --runs="$(ls -d "$OUT"/t1/* | paste -sd,),$OUT/grid_sigma_lambda" \
  --render_episodes=0 --out="$OUT/report.md"
cp "$OUT/report_files/curves.svg" docs/figures/results_curves.svg
"$CROWDRL" report --runs="$OUT/long/constvel_crowdnav_s1_3M,$OUT/long/constvel_ours_s1_3M" \
  --render_episodes=0 --out="$OUT/long/report.md"
cp "$OUT/long/report_files/curves.svg" docs/figures/results_curves_3M.svg
cp "$OUT/grid_sigma_lambda/heatmap_sr.svg" docs/figures/grid_heatmap_sr.svg
cp "$OUT/grid_sigma_lambda/heatmap_itr.svg" docs/figures/grid_heatmap_itr.svg
cp "$OUT/report_files/grid_sigma_lambda_curves.svg" docs/figures/grid_curves.svg
echo "reproduce_results: done; report in $OUT/report.md"
