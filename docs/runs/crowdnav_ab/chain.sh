#!/usr/bin/env bash
# issue 36 item 3: the shorter crowdnav-network bf16/f32 A/B (3 M env steps, Const vel + HH Attn, crowdnav reward, seed 0).
# Both arms run at once (one update thread each) so that they share the machine's conditions.
set -uo pipefail
cd /work/main
B=/work/runs/bin/crowdrl-250150b
R=configs/crowdrl/constvel_hhattn_crowdnav_10m.textproto
arm=$1
run=/work/runs/cn_ab/crowdnav_crowdnav_${arm}_s0
if ! /work/main/scripts/run_finished.sh "$run"; then
  if [ -d "$run/checkpoints" ]; then
    /usr/bin/time -v "$B" train --resume --run_dir="$run" --skip_eval >> "$run.log" 2>&1
  else
    /usr/bin/time -v "$B" train --config="$R" --set policy.kind=crowdnav --set ppo.total_env_steps=3000000 \
      --set ppo.update_threads=1 --set ppo.matmul_precision=$arm --run_dir="$run" --skip_eval > "$run.log" 2>&1
  fi
fi
/work/main/scripts/run_finished.sh "$run" || exit 1  # stopped: resume, do not evaluate
[ -f "$run/validation500.json" ] || "$B" eval --checkpoint="$run" --first_seed=425 --cases=500 --out="$run/validation500.json" >> "$run.log" 2>&1
/work/main/scripts/run_finished.sh "$run" && echo "$arm done $(date -u +%H:%M)" >> /work/runs/cn_ab/chain.out
