#!/usr/bin/env bash
# The 3D Taylor-Green vortex at Re = 1600, 64^3, to t = 11 with the four closures (the product default of decision 020,
# the paper's delta-LES-SPH, LES off and the sigma model at the paper's kernel): eps_max and t(eps_max) against the DNS
# (1.2858e-2 at t = 8.97; target within 10% and +-1.0), for docs/validation.md#tgv3d
# priority: 4
set -uo pipefail
exec bash benchmarks/gpu/tgv_job.sh 64 all 11
