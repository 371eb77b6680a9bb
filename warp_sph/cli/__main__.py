"""`python -m warp_sph.cli`: what the console script warp-sph runs."""
import sys

from .entry import main

sys.exit(main())
