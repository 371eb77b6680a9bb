#!/usr/bin/env bash
# The 3D Taylor-Green vortex at Re = 1600, 128^3, to t = 9.5 with classical delta-SPH without mu^T at the paper's kernel: eps_max and t(eps_max) against the DNS
# (target within 10% and +-1.0 of 8.97), for docs/validation.md#tgv3d
# priority: 4
set -uo pipefail
exec bash benchmarks/gpu/tgv_job.sh 128 off 9.5
