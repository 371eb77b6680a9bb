#!/usr/bin/env bash
# Piece 2 of the two-phase davinci_jet (the seed's air frame and 20% air dispersed, ratio 1:5) at H_J/dx = 20 to t = 5.8 s with the defaults (the impedance interface at the air's acoustic step, decision 021), for docs/davinci.md (Fig. 5 left: Q = 200 iso at 2.6 s; Fig. 7: the air particles at 4.2 s; Fig. 9: the top view at 5.8 s): resumes /tmp/dv_20_2, ~6.7 min of solver time (the whole run ~27,600 steps, ~35 min on an H100 by the single-phase rate), renders the iso, air, slice and leonardo views and a one-support mid-plane slab at 2.6, 4.2 and 5.8 s when reached
# priority: 2
# after: davinci_r20_two_phase_01
set -uo pipefail
VIEWS="iso,air,slice,leonardo" FRAMES_AT="2.6 4.2 5.8" OUTPUT_EVERY=0.2 SLAB_ARGS="--half-width 0.06" \
  exec bash benchmarks/gpu/dv_piece.sh 20 2 5.8 400
