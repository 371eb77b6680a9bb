#!/usr/bin/env bash
# The 3D Taylor-Green vortex at Re = 1600, 64^3, to t = 11 with the three closures (defaults, LES off, the sigma model) and M3 off (decision 019): eps_max and t(eps_max) against the DNS (1.2858e-2 at t = 8.97), for docs/validation.md#tgv3d
# priority: 4
set -uo pipefail
exec bash benchmarks/gpu/tgv_job.sh 64 all 11
