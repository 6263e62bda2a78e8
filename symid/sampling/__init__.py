"""Informed sample selection: learn from the few buffer samples that matter.

The sample-selection methods of Derner et al. ("Model Learning with Sample
Selection") behind one interface, :class:`SelectionMethod` (``select(X, y, n, ...)``),
and the iterative algorithm that grows a training set from ``n0`` buffer samples,
:class:`IterativeSelection`, whose record is a :class:`SelectionHistory`.

- uninformed: :class:`Sequential`, :class:`Random`;
- informed: :class:`MaxVariance`, :class:`OutputCoverage`, :class:`PERMIT`;
- ours (the seed's future work, outlier detection): :class:`RobustPERMIT`, PERMIT that
  refuses samples whose error the model set cannot explain (e.g. sensor faults).
"""

from symid.sampling._base import REFUSED, Selection, SelectionContext, SelectionMethod
from symid.sampling._history import SelectionHistory, SelectionStep
from symid.sampling._iterative import DEFAULT_SR, METHODS, IterativeSelection, make_method
from symid.sampling._methods import PERMIT, MaxVariance, OutputCoverage, Random, Sequential
from symid.sampling._robust import RobustPERMIT, inconsistency

__all__ = [
    "DEFAULT_SR", "METHODS", "PERMIT", "REFUSED", "IterativeSelection", "MaxVariance",
    "OutputCoverage", "Random", "RobustPERMIT", "Selection", "SelectionContext",
    "SelectionHistory", "SelectionMethod", "SelectionStep", "Sequential", "inconsistency",
    "make_method",
]
