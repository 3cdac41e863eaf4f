#!/usr/bin/env bash
# Copies the trained runs' final policies (safetensors + JSON, and SDP's frozen encoder)
# with their config, learning curve, episode log and timing into models/policies/.
set -euo pipefail
cd "$(dirname "$0")/.."
RUNS=${RUNS:-runs}
for run in "$RUNS"/*/; do
  name=$(basename "$run")
  [ -f "$run/policy/policy.json" ] || { echo "skip $name (no policy yet)"; continue; }
  dest="models/policies/$name"
  rm -rf "$dest"; mkdir -p "$dest"
  cp -r "$run/policy/." "$dest/"
  for f in config.yaml episodes.csv timing.json learning_curve.png; do
    [ -f "$run/$f" ] && cp "$run/$f" "$dest/"
  done
  echo "exported $dest"
done
.venv/bin/python -c "
import sys
from drake_tactile.rl.train import plot_learning_curves
print('wrote', plot_learning_curves(sys.argv[2:], sys.argv[1]))
" models/policies/learning_curves.png $(for n in sdp dr box ball cylinder bell cone; do [ -f "models/policies/$n/episodes.csv" ] && echo "models/policies/$n"; done)
