"""Reproductions of the papers' experiments and the main job (``symid demo``)."""

from symid.experiments._demo import DemoResult, run_demo

__all__ = ["DemoResult", "run_demo"]
