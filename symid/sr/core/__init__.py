"""What the SR engines share: the node population, least squares, NSGA ranking, budgets,
parameter checks, the accuracy--complexity front, constant tuning, domain checks, prior
features, working subsamples and the final-model bookkeeping.

Nothing here knows an engine; the engines (:mod:`symid.sr.sngp`, :mod:`symid.sr.mggp`,
:mod:`symid.sr.bosngp`) import these modules directly.
"""
