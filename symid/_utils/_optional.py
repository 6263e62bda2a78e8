"""Optional dependencies: one import that names the extra to install when it is missing.

The extras are those of ``pyproject.toml``; every module that needs an optional package
imports it through :func:`require`, so the message a user sees has one form.
"""

from __future__ import annotations

import importlib

EXTRAS = {"gymnasium": "gym", "mujoco": "mujoco", "shimmy": "dm-control", "distributed": "dask",
          "matplotlib": "plot", "pyarrow": "parquet", "casadi": "export", "jax": "jax",
          "mcap": "logs", "mcap_ros2": "logs", "rosbags": "logs"}
"""The extra that installs each optional top-level package."""


def require(module: str, needs: str):
    """The imported ``module`` (e.g. ``"gymnasium"``, ``"distributed"``).

    Parameters
    ----------
    module : str
        A module of one of the optional packages of :data:`EXTRAS`.
    needs : str
        The start of the message, what needs the module and the verb
        (``"plots need"``, ``"running on Dask needs"``).

    Raises
    ------
    ImportError
        ``'<needs> <package>: pip install "symid[<extra>]"'`` when the module cannot
        be imported.
    """
    package = module.split(".")[0]
    if package not in EXTRAS:
        raise ValueError(f"{package!r} is not an optional dependency of symid; known: "
                         f"{sorted(EXTRAS)}")
    try:
        return importlib.import_module(module)
    except ImportError:
        raise ImportError(f'{needs} {package}: pip install "symid[{EXTRAS[package]}]"'
                          ) from None
