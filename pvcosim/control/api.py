"""The strategy interface under its former name: a documented re-export.

The interface lives in :mod:`pvcosim.control.strategy_api` (docs/controllers.md). Users'
strategies written against ``from pvcosim.control.api import Commands, ControlSetup, ...`` keep
working: this module re-exports the same objects (``pvcosim.control.api.Commands is
pvcosim.control.strategy_api.Commands``). New code imports :mod:`pvcosim.control.strategy_api`.
"""

from pvcosim.control import strategy_api as _strategy_api
from pvcosim.control.strategy_api import *  # noqa: F403

__all__ = list(_strategy_api.__all__)
