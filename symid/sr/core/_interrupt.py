"""The warning a fit gives when Ctrl-C stopped its search early."""


class FitInterrupted(UserWarning):
    """A search was stopped by ``KeyboardInterrupt``; the model is the best found so far.

    Interactive users keep that model.  Batch callers (the experiments runner) check
    for this category and treat the run as interrupted rather than finished, so a
    stored result is never one of a shortened search.
    """
