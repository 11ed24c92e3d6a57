#!/bin/bash
# Slurm: the learner on the first node, a router beside it, actors on every task of the job.
#   sbatch deploy/slurm/train.sbatch
#SBATCH --job-name=l2e
#SBATCH --nodes=4
#SBATCH --ntasks-per-node=8
#SBATCH --time=04:00:00
set -euo pipefail
LEARNER_HOST=$(scontrol show hostnames "$SLURM_JOB_NODELIST" | head -n 1)
CONFIG=runs/slurm-$SLURM_JOB_ID.yaml
mkdir -p runs
cat > "$CONFIG" <<YAML
run_name: slurm-$SLURM_JOB_ID
transport: {mode: client, connect: ["tcp/$LEARNER_HOST:7447"]}
actor_transport: {mode: client, connect: ["tcp/$LEARNER_HOST:7447"]}
YAML
srun --nodes=1 --ntasks=1 -w "$LEARNER_HOST" l2e router --listen tcp/0.0.0.0:7447 &
sleep 5
srun --nodes=1 --ntasks=1 -w "$LEARNER_HOST" l2e learner "$CONFIG" --run-dir "runs/slurm-$SLURM_JOB_ID" &
sleep 5
# one actor per remaining task; SLURM_PROCID makes the ids distinct
srun --ntasks=$((SLURM_NTASKS - 2)) bash -c 'l2e actor '"$CONFIG"' --id $SLURM_PROCID --run-dir /tmp/l2e-$SLURM_JOB_ID'
wait
