#!/usr/bin/env bash
# Trains the paper's seven policies in two parallel lanes (one per core; resumable:
# rerun to continue from the runs' last checkpoints), into $RUNS/NAME.
#
# Stage 1: SDP and DR with the objects drawn uniformly (into $RUNS/base/sdp and
# $RUNS/base/dr), and the five single-object policies.
# Stage 2: SDP and DR fine-tuned from their stage-1 checkpoints with the cone drawn 3x
# as often as each other training object (--object-weights cone=3, --init-from), both to
# the same total of steps, into $RUNS/sdp and $RUNS/dr.
#
# SEED picks the training seed of every run (the committed policies use 0); SINGLES=0
# skips the five single-object policies (e.g. to replicate SDP and DR under another seed:
# SEED=1 SINGLES=0 RUNS=runs/seed1 scripts/train_policies.sh).
#
# The committed policies under models/policies/ were made by these commands with these
# defaults, but in sessions (stopped and resumed; see models/policies/README.md); then
# scripts/export_policies.sh copies them into models/policies/.
set -euo pipefail
cd "$(dirname "$0")/.."
STEPS_SDP=${STEPS_SDP:-130000}       # stage 1, SDP
STEPS_DR=${STEPS_DR:-100000}         # stage 1, DR
STEPS_TUNED=${STEPS_TUNED:-230000}   # stage 2, SDP and DR (total, counting stage 1)
STEPS_SINGLE=${STEPS_SINGLE:-10000}  # each single-object policy
CONTACT_REWARD=${CONTACT_REWARD:-10}  # nats per new contact point on top of Eq. 7
WEIGHTS=${WEIGHTS:-cone=3}           # stage 2 draw weights
SEED=${SEED:-0}
SINGLES=${SINGLES:-1}                # 0: SDP and DR only
RUNS=${RUNS:-runs}
DT=.venv/bin/drake-tactile
mkdir -p "$RUNS/base"
train() {  # OUT VARIANT STEPS [extra train-policy arguments]
  local out=$1 variant=$2 steps=$3
  shift 3
  $DT train-policy --variant "$variant" --steps "$steps" --seed "$SEED" --contact-reward "$CONTACT_REWARD" \
    --out "$RUNS/$out" "$@"
}
lane_a() {
  train base/sdp sdp "$STEPS_SDP"
  train sdp sdp "$STEPS_TUNED" --object-weights "$WEIGHTS" --init-from "$RUNS/base/sdp"
  [ "$SINGLES" = 0 ] && return
  for obj in box ball cone; do train "$obj" single "$STEPS_SINGLE" --object "$obj"; done
}
lane_b() {
  train base/dr dr "$STEPS_DR"
  train dr dr "$STEPS_TUNED" --object-weights "$WEIGHTS" --init-from "$RUNS/base/dr"
  [ "$SINGLES" = 0 ] && return
  for obj in cylinder bell; do train "$obj" single "$STEPS_SINGLE" --object "$obj"; done
}
lane_a > "$RUNS/lane_a.log" 2>&1 &
a=$!
lane_b > "$RUNS/lane_b.log" 2>&1 &
b=$!
wait $a; wait $b
