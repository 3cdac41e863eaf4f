#!/usr/bin/env bash
# Trains the paper's seven policies one after another (resumable: rerun to continue).
# The committed policies under models/policies/ were made by exactly this script.
set -euo pipefail
cd "$(dirname "$0")/.."
STEPS=${STEPS:-3000}
DT=.venv/bin/drake-tactile
$DT train-policy --variant sdp --steps "$STEPS" --seed 0 --out runs/sdp
$DT train-policy --variant dr --steps "$STEPS" --seed 0 --out runs/dr
for obj in box ball cylinder bell cone; do
  $DT train-policy --variant single --object "$obj" --steps "$STEPS" --seed 0 --out "runs/$obj"
done
