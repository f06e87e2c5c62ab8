"""Small shared helpers: argument conversion and broadcasting with readable errors."""

import numpy as np


def as_arrays(**named):
    """Convert named inputs to float64 arrays broadcast to one common shape.

    Parameters
    ----------
    **named : array_like
        The arguments, by name (the names are used in error messages).

    Returns
    -------
    shape : tuple of int
        The common broadcast shape.
    arrays : list of numpy.ndarray
        The inputs as float64 arrays, broadcast (read-only views) to ``shape``, in argument order.

    Raises
    ------
    ValueError
        When the shapes do not broadcast; the message names every argument and its shape.
    """
    arrs = [np.asarray(v, dtype=np.float64) for v in named.values()]
    try:
        shape = np.broadcast_shapes(*(a.shape for a in arrs))
    except ValueError:
        desc = ", ".join(f"{k} {a.shape}" for k, a in zip(named, arrs))
        raise ValueError(f"input shapes do not broadcast: {desc}") from None
    return shape, [np.broadcast_to(a, shape) for a in arrs]


def scalar_or_array(x, shape):
    """Return a numpy scalar for a 0-d result, else the array reshaped to ``shape``."""
    x = np.asarray(x).reshape(shape)
    return x[()] if x.ndim == 0 else x
