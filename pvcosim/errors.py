"""The errors a model raises to stop a run with a message of its own (no traceback).

The bus's participant (:mod:`pvcosim.bus.participant`) catches them around a model's set-up
and steps and stops the run with their message; the models (the controller's strategies,
the pools) raise them. Kept here, below both, so that neither imports the other for them.
"""


class SetupError(RuntimeError):
    """A model that cannot set up (e.g. a user's strategy raised); the message is complete,
    the service exits with it and no traceback."""


class StepError(RuntimeError):
    """A model's own account of why its step failed: the message names what and the step."""
