#!/usr/bin/env bash
# The bf16 / f32 learning A/B of issue 36 (lite, const_vel, crowdnav reward recipe, seed 0).
set -uo pipefail
cd /work/main
B=/work/runs/bin/crowdrl-ed957c5
R=configs/crowdrl/constvel_hhattn_crowdnav_10m.textproto
for arm in bf16 f32; do
  run=/work/runs/ab/lite_crowdnav_${arm}_s0
  if [ ! -f "$run/summary.json" ]; then
    if [ -d "$run/checkpoints" ]; then
      /usr/bin/time -v "$B" train --resume --run_dir="$run" --skip_eval > "$run.log" 2>&1
    else
      /usr/bin/time -v "$B" train --config="$R" --set ppo.matmul_precision=$arm --run_dir="$run" --skip_eval > "$run.log" 2>&1
    fi
  fi
  [ -f "$run/validation500.json" ] || "$B" eval --checkpoint="$run" --first_seed=425 --cases=500 --out="$run/validation500.json" >> "$run.log" 2>&1
  [ -f "$run/eval.json" ] || "$B" eval --checkpoint="$run" --cases=500 --out="$run/eval.json" >> "$run.log" 2>&1
  [ -f "$run/density.json" ] || "$B" eval --checkpoint="$run" --humans=10,15,20,25,30 --cases=500 --out="$run/density.json" >> "$run.log" 2>&1
  echo "$arm done $(date -u +%H:%M)" >> /work/runs/ab/chain.out
done
