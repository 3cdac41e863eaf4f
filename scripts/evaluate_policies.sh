#!/usr/bin/env bash
# The committed Table III / Fig. 11 analogues in results/table3*/ were made with exactly
# these settings from the committed policies in models/policies/ (in parts merged with
# `evaluate --update`, which gives the same table; their READMEs list the calls).
set -euo pipefail
cd "$(dirname "$0")/.."
DT=.venv/bin/drake-tactile
WORKERS=${WORKERS:-2}
mkdir -p results/table3
# Sampled actions, seeded per trial: the 10 trials differ (the paper's 10 trials).
$DT evaluate --trials 10 --stochastic --workers "$WORKERS" --out results/table3 --json | tail -1 > results/table3/summary.json.tmp
mv results/table3/summary.json.tmp results/table3/summary.json
# The mean actions: policies and station are deterministic, so one trial is all there is.
mkdir -p results/table3_deterministic
$DT evaluate --trials 1 --workers "$WORKERS" --out results/table3_deterministic --json | tail -1 \
  > results/table3_deterministic/summary.json
