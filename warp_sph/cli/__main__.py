"""`python -m warp_sph.cli`: what the console script warp-sph runs."""
import sys

from .entry import main

if __name__ == "__main__":  # not when a walk of the package imports it
    sys.exit(main())
