"""pvcosim: a distributed co-simulation of a PV-rich residential community on Eclipse Zenoh.

The Python API (docs/api.md): :func:`run` a scenario, :func:`load` a results folder,
:func:`compare` runs; imported when first used, so that the services, which import this
package too, do not load pandas for it.
"""

import os as _os

__version__ = "0.1.0"

# In a source checkout, services/, deploy/ and fmus/ lie beside this folder; an install maps
# them to pvcosim.services, pvcosim.deploy and pvcosim.fmus (pyproject.toml). A Python started
# in the checkout imports this folder rather than the installed package (the current folder
# comes first on sys.path), so those subpackages are looked for beside it too: the README's
# Python example works from the checkout after a plain `pip install .`.
_root = _os.path.dirname(_os.path.dirname(_os.path.abspath(__file__)))
if _os.path.isfile(_os.path.join(_root, "pyproject.toml")) and _os.path.isfile(
    _os.path.join(_root, "deploy", "__init__.py")
):
    __path__.append(_root)  # noqa: F821 - the package's own __path__

__all__ = ["Results", "RunFailed", "compare", "load", "run"]


def __getattr__(name: str):
    if name in __all__:
        from pvcosim import api

        return getattr(api, name)
    raise AttributeError(f"module 'pvcosim' has no attribute {name!r}")
