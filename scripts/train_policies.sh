#!/usr/bin/env bash
# Trains the paper's seven policies in two parallel lanes (one per core; resumable:
# rerun to continue from the runs' last checkpoints), into $RUNS/NAME.
# The committed policies under models/policies/ were made by this script with its
# defaults, except that SDP and DR ran in sessions (STEPS_ALL=50000, then resumed to
# 100000, and SDP to 130000, by their train-policy commands, see
# models/policies/README.md); then
# scripts/export_policies.sh copies them into models/policies/.
set -euo pipefail
cd "$(dirname "$0")/.."
STEPS_ALL=${STEPS_ALL:-100000}       # SDP and DR (all five training objects)
STEPS_SINGLE=${STEPS_SINGLE:-10000}  # each single-object policy
CONTACT_REWARD=${CONTACT_REWARD:-10}  # nats per new contact point on top of Eq. 7
RUNS=${RUNS:-runs}
DT=.venv/bin/drake-tactile
mkdir -p "$RUNS"
train() {  # NAME VARIANT STEPS [OBJECT]
  local extra=()
  [ $# -ge 4 ] && extra=(--object "$4")
  $DT train-policy --variant "$2" "${extra[@]}" --steps "$3" --seed 0 \
    --contact-reward "$CONTACT_REWARD" --out "$RUNS/$1"
}
lane_a() {
  train sdp sdp "$STEPS_ALL"
  for obj in box ball cone; do train "$obj" single "$STEPS_SINGLE" "$obj"; done
}
lane_b() {
  train dr dr "$STEPS_ALL"
  for obj in cylinder bell; do train "$obj" single "$STEPS_SINGLE" "$obj"; done
}
lane_a > "$RUNS/lane_a.log" 2>&1 &
a=$!
lane_b > "$RUNS/lane_b.log" 2>&1 &
b=$!
wait $a; wait $b
