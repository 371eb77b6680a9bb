#!/usr/bin/env bash
# The 3D Taylor-Green vortex at Re = 1600, 128^3, to t = 9.5, defaults and LES off with M3 off (decision 019): eps_max and t(eps_max) against the DNS, for docs/validation.md#tgv3d
# priority: 4
set -uo pipefail
exec bash benchmarks/gpu/tgv_job.sh 128 both 9.5
