"""Errors a user sees: each names the parameter or the particles at fault."""


class WarpSPHError(Exception):
    """Base class of warp-sph errors."""


class ConfigError(WarpSPHError, ValueError):
    """A parameter is invalid (bad value, unknown scene/device, unsafe CFL, unreadable file...)."""


class SimulationBlowUp(WarpSPHError, RuntimeError):
    """The run became non-physical (NaN, density out of bounds, particle outside the domain)."""

    def __init__(self, message, diagnostics=None, last_good_path=None):
        super().__init__(message)
        self.diagnostics = diagnostics or {}
        self.last_good_path = last_good_path


class CapacityError(SimulationBlowUp):
    """The particle count would exceed the preallocated device capacity (open boundaries), or the Verlet list its
    slot limit or the device memory."""


class OutputError(WarpSPHError, OSError):
    """An output file could not be written (e.g. no space left on the device); the message names the file."""

    def __str__(self):
        return str(self.args[0]) if self.args else "output error"
