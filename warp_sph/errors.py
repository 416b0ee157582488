"""Errors a user can act on."""


class InputError(ValueError):
    """Bad input, detected before any work: the message names the problem and the fix."""


class SimulationError(RuntimeError):
    """A run that went unstable or cannot continue: the message names step, time and particle."""
