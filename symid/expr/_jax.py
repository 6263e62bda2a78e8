"""Models as JAX functions: jit-able, differentiable, vectorised over rows.

*Ours*: the trees are walked by :func:`symid.expr._backend.model_value` with ``jax.numpy``'s
operations (``where`` for the protections ``predict`` computes, with the safe operand inside
the protected branch, so ``jax.grad`` never meets the pole).  JAX computes in 32-bit floats
unless 64-bit mode is on (``jax.config.update("jax_enable_x64", True)``, or ``with
jax.enable_x64(True):``); in 64-bit mode the values agree with ``predict`` to rounding.
"""

from __future__ import annotations

from functools import cache

from symid._utils._optional import require
from symid.expr._backend import Backend, model_value


def _jax():
    return require("jax", "exporting a model to JAX needs")


@cache
def jax_backend() -> Backend:
    """``jax.numpy``'s operations for :func:`model_value`."""
    _jax()
    import jax.numpy as jnp

    names = ("sin", "cos", "tan", "sign", "tanh", "exp", "log", "sqrt")
    return Backend(where=jnp.where, abs=jnp.abs, minimum=jnp.minimum,
                   functions={n: getattr(jnp, n) for n in names})


def jax_expression(model, z):
    """The model's output from ``z``, a JAX array whose last axis holds the variables in
    the model's order (shape ``(n_variables,)`` for one sample, ``(n, n_variables)`` for
    rows); the result has ``z``'s shape without that axis."""
    import jax.numpy as jnp

    if z.shape[-1] != len(model.variables):
        raise ValueError(f"the model reads {len(model.variables)} variables "
                         f"({', '.join(model.variables)}), z has {z.shape[-1]} on its last "
                         "axis")
    out = model_value(model, lambda j: z[..., j], jax_backend())
    return out + jnp.zeros(z.shape[:-1], dtype=z.dtype)   # an array even without features


class JaxFunction:
    """A model as a function of JAX arrays, ``f(z) -> y``: pass it to ``jax.jit``,
    ``jax.grad``, ``jax.vmap``.

    Parameters
    ----------
    model : LinearModel

    Notes
    -----
    ``z`` is one sample (shape ``(n_variables,)``) or rows (``(n, n_variables)``), the
    variables in ``variables`` order; the function holds the model's constants only, so
    a jitted copy is as fast as hand-written JAX.
    """

    def __init__(self, model):
        _jax()
        self.model = model
        self.variables = tuple(model.variables)
        self.__name__ = f"{model.target}_jax"

    def __call__(self, z):
        import jax.numpy as jnp

        return jax_expression(self.model, jnp.asarray(z))

    def __repr__(self) -> str:
        return f"JaxFunction({self.model.target}; {', '.join(self.variables)})"


def jax_function(model) -> JaxFunction:
    """The model as a :class:`JaxFunction` (needs ``jax``: ``pip install "symid[jax]"``)."""
    return JaxFunction(model)
