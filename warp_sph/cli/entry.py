"""main(): parse, dispatch to the command, and turn what it raises into one line on stderr and an exit code."""
from __future__ import annotations

import signal
import sys
import warnings

from .arguments import build_parser
from .commands import cmd_bench, cmd_list, cmd_post, cmd_render, cmd_validate
from .common import (
    EXIT_BLOWUP,
    EXIT_CONFIG,
    EXIT_FAILED,
    EXIT_INTERRUPTED,
    EXIT_TERMINATED,
    PROG,
    Terminated,
    UsageError,
    one_line,
    raise_terminated,
)
from .run_command import cmd_run


def _show_warning(message, category, filename, lineno, file=None, line=None):
    print(f"{PROG}: warning: {one_line(message)}", file=sys.stderr)


def _what_was_done(command) -> str:
    """What an interrupted command leaves behind (every file is replaced whole, so none is half-written)."""
    if command == "post":
        return (" during post: the snapshots and USD frames finished so far hold their results, the others are as "
                "they were (each file is replaced whole); run the command again to finish")
    if command == "render":
        return " during render: the PNG frames written so far are complete; run the command again to finish"
    return ""


def main(argv=None) -> int:
    """Run the CLI with `argv` (default sys.argv[1:]); returns the exit code."""
    from warp_sph.simulation import wall_clock  # looked up at each call (tests replace it by a fake clock)

    _command_start = wall_clock()  # --wall-limit counts from here
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except UsageError as e:
        print(str(e), file=sys.stderr)
        return EXIT_CONFIG
    except SystemExit as e:  # --help
        return int(e.code or 0) if not isinstance(e.code, str) else EXIT_CONFIG

    from warp_sph.errors import ConfigError, SimulationBlowUp

    commands = {"list": cmd_list, "run": cmd_run, "validate": cmd_validate, "post": cmd_post, "render": cmd_render,
                "bench": cmd_bench}
    args.command_start = _command_start
    old_term = None
    if args.command in ("run", "post", "render"):  # a batch system's SIGTERM: handled like Ctrl-C, exit 143
        try:
            old_term = signal.signal(signal.SIGTERM, raise_terminated)
        except ValueError:  # not the main thread
            pass
    try:
        with warnings.catch_warnings():  # a scene's warnings (e.g. fluid outside the walls) as one line each
            warnings.showwarning = _show_warning
            return commands[args.command](args)
    except ConfigError as e:
        print(f"{PROG}: error: {one_line(e)}", file=sys.stderr)
        return EXIT_CONFIG
    except UsageError as e:  # a command's own options (bench)
        print(str(e), file=sys.stderr)
        return EXIT_CONFIG
    except SimulationBlowUp as e:  # from a command other than run (e.g. a validation case)
        print(f"{PROG}: {e}", file=sys.stderr)
        return EXIT_BLOWUP
    except KeyboardInterrupt as e:
        what = "terminated (SIGTERM)" if isinstance(e, Terminated) else "interrupted"
        print(f"{PROG}: {what}{_what_was_done(args.command)}", file=sys.stderr)
        return EXIT_TERMINATED if isinstance(e, Terminated) else EXIT_INTERRUPTED
    except OSError as e:  # disk full, permissions... while writing output
        print(f"{PROG}: error: {one_line(e)}", file=sys.stderr)
        return EXIT_FAILED
    finally:
        if old_term is not None:
            signal.signal(signal.SIGTERM, old_term)
