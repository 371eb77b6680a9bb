#!/usr/bin/env bash
# Piece 3 of the single-phase davinci_jet at H_J/dx = 20 to t = 10.4 s with the defaults (M3 off, the Verlet list grown on overflow), for docs/davinci.md (Figs. 2-4, the time series): resumes /tmp/dv_20_1, ~8 min of solver time (the whole run ~17 min at 2.6e7 particle-steps/s with outputs on an H100), renders and a mid-plane slab at 1.5 s and 5.0 s when reached
# priority: 1
# after: davinci_r20_single_02
set -uo pipefail
FRAMES_AT="1.5 5.0" exec bash benchmarks/gpu/dv_piece.sh 20 1 10.4 480
