"""symid: analytic models of robot dynamics from small data sets."""

__version__ = "0.1.0"
