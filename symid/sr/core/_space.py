"""The search space every engine's run is configured with, composed into its settings.

A run of SNGP, MGGP or BOSNGP builds trees from the same things: the compiled function
set (``opcodes``), the table of constants a terminal may take, the deepest tree, the
prior-feature columns held in every model (the last ``n_fixed`` of ``X``) and the box a
feature must be safe on.  :class:`SearchSpace` holds them once; the engine configs
(:class:`~symid.sr.SNGPConfig`, :class:`~symid.sr.MGGPConfig`,
:class:`~symid.sr.BOConfig`) hold it as ``space`` beside their own settings.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from symid.expr import resolve_functions

DEFAULT_CONSTANTS = (0.5, 1.0, 2.0)


@dataclass(frozen=True)
class SearchSpace:
    """What a run may build.

    Parameters
    ----------
    opcodes : tuple of int
        Compiled codes of the function set.
    constants : tuple of float, default=(0.5, 1.0, 2.0)
        Values a constant terminal may take.
    max_depth : int, default=7
        Deepest tree (SNGP's and BOSNGP's features, MGGP's genes).
    n_fixed : int, default=0
        The last ``n_fixed`` columns of ``X`` are prior features, held in every model.
    domain_margin : float or None, default=0.1
        Features must be safe on the training box plus this margin (None: no check).
    domain_box : tuple or None, default=None
        That box, ``(lower, upper)``, when the run sees only some of the training rows.
    """

    opcodes: tuple[int, ...]
    constants: tuple[float, ...] = DEFAULT_CONSTANTS
    max_depth: int = 7
    n_fixed: int = 0
    domain_margin: float | None = 0.1
    domain_box: tuple | None = None


SPACE_FIELDS = frozenset(f.name for f in dataclasses.fields(SearchSpace))


def search_space(functions, constants, max_depth: int, n_fixed: int = 0,
                 domain_margin: float | None = 0.1) -> SearchSpace:
    """The space of an estimator's parameters (function names or a set, constants)."""
    return SearchSpace(
        opcodes=tuple(f.opcode for f in resolve_functions(functions)),
        constants=tuple(float(c) for c in np.asarray(constants, float).reshape(-1)),
        max_depth=int(max_depth), n_fixed=int(n_fixed),
        domain_margin=None if domain_margin is None else float(domain_margin))


class SpaceConfig:
    """Mixin of the engine configs: ``build`` takes the space's fields and the engine's
    in one call, ``with_space`` changes fields of the space."""

    DEFAULT_DEPTH: ClassVar[int] = 7

    if TYPE_CHECKING:  # what the engine configs (dataclasses with a ``space``) have
        __dataclass_fields__: ClassVar[dict[str, dataclasses.Field[Any]]]
        space: SearchSpace

        def __init__(self, *, space: SearchSpace, **fields: Any) -> None: ...

    @classmethod
    def build(cls, **fields):
        """The config from keyword fields; those of :class:`SearchSpace` go to ``space``
        (``max_depth`` defaults to the engine's :attr:`DEFAULT_DEPTH`)."""
        space = {k: fields.pop(k) for k in list(fields) if k in SPACE_FIELDS}
        space.setdefault("max_depth", cls.DEFAULT_DEPTH)
        return cls(space=SearchSpace(**space), **fields)

    def with_space(self, **changes):
        """A copy whose space has ``changes``."""
        return dataclasses.replace(self, space=dataclasses.replace(self.space, **changes))
