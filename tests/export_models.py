"""The test models the CasADi and JAX export tests share: one with every protection at work
on some rows (division by zero, log(0), a saturated exp, sqrt and sign of negatives), one
smooth everywhere (for derivatives)."""

from symid.expr import LinearModel

PROTECTED = LinearModel(0.25, [1.0, 2.0, -1.0, 0.5, 1.0, 0.3],
                        ["x / (y - y)", "log(x - x)", "exp(1000 * z)", "sqrt(y)", "sign(z)",
                         "x * cos(z) / (1 + square(y))"],
                        ["x", "y", "z"], target="v")

SMOOTH = LinearModel(-0.5, [1.0, 0.3, 2.0, -0.7],
                     ["x * cos(z) / (1 + square(y))", "exp(0.5 * y) * sin(x)", "log(2 + x * x)",
                      "sqrt(1 + z * z) * tanh(y)"], ["x", "y", "z"], target="w")
