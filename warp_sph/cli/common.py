"""What the CLI's modules share: the program name, the exit codes, SIGTERM as an interrupt, the parser that returns
instead of exiting, the CLI's spelling of the run rules' options, and a few lines of output."""
from __future__ import annotations

import argparse

from warp_sph.run_rules import OptionNames

PROG = "warp-sph"
EXIT_OK, EXIT_FAILED, EXIT_CONFIG, EXIT_BLOWUP, EXIT_INTERRUPTED, EXIT_TERMINATED = 0, 1, 2, 3, 130, 143
# the run rules' messages (warp_sph/run_rules.py) in the options of `warp-sph run`
CLI_NAMES = OptionNames(out_dir="--out", overwrite="--overwrite", resume="--resume", restart="--restart",
                        t_end="--t-end", output_every="--output-every", wall_limit="--wall-limit",
                        resolution="--resolution", setting="--set")


class Terminated(KeyboardInterrupt):
    """SIGTERM (a batch system ending the job): handled as an interrupt, exit 143."""


def raise_terminated(signum, frame):
    raise Terminated()


class UsageError(Exception):
    """argparse usage error (reported in argparse's format, exit 2)."""


class ArgumentParser(argparse.ArgumentParser):
    def error(self, message):  # argparse would call sys.exit; main() returns the code instead
        raise UsageError(f"{self.format_usage()}{self.prog}: error: {message}")


def one_line(msg) -> str:
    return " ".join(str(msg).split())


def default_device():
    import warp as wp

    from warp_sph.device import init_warp

    init_warp()
    return "cuda" if wp.is_cuda_available() else "cpu"


def print_usd(s):
    if s.get("frames"):
        print(f"{PROG}: USD {s['top']}: {s['frames']} frame(s), {s['bytes'] / 1e6:.4g} MB, "
              f"{s['bytes_per_particle_frame']:.1f} B per particle per frame; per frame {s['surfaces_s_per_frame']:.3g} s "
              f"iso-surfaces + {s['usd_s_per_frame']:.3g} s USD")
