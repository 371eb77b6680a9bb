"""Command-line interface: ``warp-sph list | run | validate | post | render | bench``.

    warp-sph list
    warp-sph run dam_break_2d --resolution 80 --t-end 0.5 --set C_S=0 --set tank_length=4
    warp-sph run dam_break_2d --resolution 80 --restart runs/dam_break_2d/snapshot_00005.h5 --t-end 1.0
    warp-sph run dam_break_2d --resolution 80 --out runs/db --wall-limit 3500   # stops cleanly: checkpoint.h5
    warp-sph run dam_break_2d --out runs/db --resume --wall-limit 3500         # the next piece of the same run
    warp-sph validate hydrostatic --quick
    warp-sph run dam_break_3d --resolution 20 --usd          # USD stage in runs/dam_break_3d/usd/run.usdc
    warp-sph post runs/dam_break_3d --usd --q 200 --every 2  # the same afterwards, from the HDF5 snapshots
    warp-sph render runs/dam_break_3d --view all --frames last  # PNG frames in runs/dam_break_3d/render/

Exit codes: 0 success (also a run stopped at its --wall-limit), 1 validation failed (or an I/O or unexpected error
during a run), 2 bad usage or configuration (warp_sph.ConfigError: one line ``warp-sph: error: ...`` on stderr), 3 the
simulation blew up, 130 interrupted (Ctrl-C), 143 terminated (SIGTERM).

Argument parsing over the library, the top layer of the package (it may import every other one):
    arguments.py    the parser (every command's options)
    values.py       option text -> values (numbers, --set into Model fields and scene parameters, --perf)
    run_command.py  `run`: the scene from its options, the run folder, a Simulation whose rules (warp_sph/run_rules.py,
                    the same for a Python script) speak the CLI's option names; the banner, the exit codes
    commands.py     list, validate, post, render, bench
    entry.py        main(): dispatch, the one-line errors and their exit codes, SIGTERM
"""
from .common import EXIT_BLOWUP, EXIT_CONFIG, EXIT_FAILED, EXIT_INTERRUPTED, EXIT_OK, EXIT_TERMINATED, PROG
from .entry import build_parser, main
from .values import parse_scene_value, performance_settings, scene_parameters, split_settings

__all__ = ["main", "build_parser", "parse_scene_value", "performance_settings", "scene_parameters", "split_settings",
           "PROG", "EXIT_OK", "EXIT_FAILED", "EXIT_CONFIG", "EXIT_BLOWUP", "EXIT_INTERRUPTED", "EXIT_TERMINATED"]
