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
# Secrets of this job, in a folder only its user reads (home directories are shared by the nodes):
# the zenoh password of every client, the router's dictionary, and the run secret that signs
# every message. Nothing of them goes into the config or runs/.
umask 077
SECRETS=$HOME/.l2e/slurm-$SLURM_JOB_ID
mkdir -p runs "$SECRETS"
openssl rand -hex 24 > "$SECRETS/password"
echo "l2e:$(cat "$SECRETS/password")" > "$SECRETS/users"
L2E_RUN_SECRET=$(openssl rand -hex 32)
export L2E_RUN_SECRET
cat > "$CONFIG" <<YAML
run_name: slurm-$SLURM_JOB_ID
transport: {mode: client, connect: ["tcp/$LEARNER_HOST:7447"], user: l2e, password_file: $SECRETS/password, dictionary_file: $SECRETS/users}
actor_transport: {mode: client, connect: ["tcp/$LEARNER_HOST:7447"], user: l2e, password_file: $SECRETS/password}
YAML
srun --nodes=1 --ntasks=1 -w "$LEARNER_HOST" l2e router "$CONFIG" --listen tcp/0.0.0.0:7447 &
sleep 5
srun --nodes=1 --ntasks=1 -w "$LEARNER_HOST" l2e learner "$CONFIG" --run-dir "runs/slurm-$SLURM_JOB_ID" &
sleep 5
# one actor per remaining task; SLURM_PROCID makes the ids distinct (single quotes on purpose:
# each task expands its own $SLURM_PROCID)
# shellcheck disable=SC2016
srun --ntasks=$((SLURM_NTASKS - 2)) bash -c 'l2e actor '"$CONFIG"' --id $SLURM_PROCID --run-dir /tmp/l2e-$SLURM_JOB_ID'
wait
