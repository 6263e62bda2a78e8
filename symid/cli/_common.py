"""What every command shares: the console, user errors, option lists, the learners."""

from __future__ import annotations

from pathlib import Path

from rich.console import Console

out = Console(highlight=False, soft_wrap=True)


class UserError(Exception):
    """A mistake in the command line or the data; reported without a traceback."""


def os_error_message(exc: OSError) -> str:
    """One line for an error of the file system: the file and what went wrong."""
    reason = exc.strerror or str(exc)
    if isinstance(exc, IsADirectoryError):
        reason = "is a directory, not a file"
    elif isinstance(exc, FileNotFoundError) and exc.filename is not None:
        reason = "no such file or directory (does its folder exist?)"
    return f"{exc.filename}: {reason}" if exc.filename is not None else reason


def names(text: str | None) -> list[str]:
    """``"a, b,c"`` -> ``["a", "b", "c"]``; ``None`` -> ``[]``."""
    return [c.strip() for c in (text or "").split(",") if c.strip()]


METHODS = ("sngp", "bosngp", "mggp")   # the SR engines of symid.learners


def terms(option: str, text: str, auto: bool = True):
    """The value of ``--n-features``/``--max-genes``: an int >= 1, or ``"auto"``."""
    text = str(text).strip()
    if auto and text == "auto":
        return text
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        wanted = "an int >= 1 or 'auto'" if auto else "an int >= 1"
        raise UserError(f"{option} must be {wanted}, got {text!r}")
    return value


def make_regressor(method: str, common: dict, specific: dict):
    """The learner of ``symid fit``: :class:`symid.SNGPRegressor`, the bi-objective
    :class:`symid.BOSNGPRegressor` (which takes the constraints of ``--prior``) or the
    multi-gene :class:`symid.MGGPRegressor`.

    ``common`` holds the settings all take, ``specific[method]`` those of one method;
    a setting given as ``None`` is left at the estimator's default.  ``n_jobs=None`` is
    one thread for BOSNGP, ``-1`` all cores.
    """
    import os

    from symid.learners import make_learner

    if method not in METHODS:
        raise UserError(f"--method must be one of {list(METHODS)}, got {method!r}")
    params = {k: v for k, v in {**common, **specific.get(method, {})}.items()
              if v is not None or k == "n_jobs"}
    if method == "bosngp":
        n_jobs = params["n_jobs"]
        params["n_jobs"] = (1 if n_jobs is None else (os.cpu_count() or 1) if n_jobs == -1
                            else n_jobs)
    return make_learner(method, allowed=METHODS, **params)


def read_prior(path: Path, targets, variables, estimator):
    """``({target: PriorKnowledge or None}, [PriorFeature])`` of a ``--prior`` TOML file.

    The features go into ``estimator`` (every model); the constraints need an
    estimator with a ``prior`` parameter (``--method bosngp``).  Errors in the file
    name the file and the line (``ValueError``, exit code 2).
    """
    from symid.prior import load_target_priors

    try:
        priors, features = load_target_priors(path, targets, variables)
    except FileNotFoundError as exc:
        raise UserError(str(exc)) from None
    if features:
        estimator.set_params(prior_features=features)
    priors = {t: pk if len(pk) else None for t, pk in priors.items()}
    if any(priors.values()) and "prior" not in estimator.get_params(deep=False):
        raise UserError(f"{path} has constraints: they need --method bosngp (the sngp "
                        "and mggp methods use only the file's [[feature]] entries)")
    return priors, features
