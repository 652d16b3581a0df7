"""The errors that stop a run with a message of their own (no traceback).

The models (the controller's strategies, the pools) raise :class:`SetupError` and
:class:`StepError`; the lockstep (:mod:`pvcosim.bus.lockstep`) catches them around a model's
set-up and steps and stops the run with their message. :class:`BusError` is the bus's own: a
service, the orchestrator or the recorder raises it when the run cannot go on, and the
services' entry point (:mod:`pvcosim.bus.entry`) exits with its message. Kept here, below all
of them, so that none imports another for them.
"""


class SetupError(RuntimeError):
    """A model that cannot set up (e.g. a user's strategy raised); the message is complete,
    the service exits with it and no traceback."""


class StepError(RuntimeError):
    """A model's own account of why its step failed: the message names what and the step."""


class BusError(RuntimeError):
    """The co-simulation cannot go on (a peer died, stayed silent, or the run was aborted)."""
