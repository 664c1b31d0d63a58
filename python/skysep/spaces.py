"""Observation and action spaces: Gymnasium's when it is importable, else small stand-ins.

Debian 12 packages neither Gymnasium nor PettingZoo. Without them, `Box` and `Dict` here have
the attributes and methods the environments' users rely on (`shape`, `dtype`, `low`, `high`,
`sample()`, `contains()`, `seed()`; `spaces` for `Dict`), so the package works either way.
"""

import numpy as np

try:  # pragma: no cover - depends on what is installed
    import gymnasium.spaces as _gym_spaces
except ImportError:  # pragma: no cover
    _gym_spaces = None

HAVE_GYMNASIUM = _gym_spaces is not None


class _Space:
    def __init__(self, shape, dtype, seed=None):
        self.shape = tuple(shape)
        self.dtype = np.dtype(dtype)
        self._np_random = np.random.default_rng(seed)

    def seed(self, seed=None):
        self._np_random = np.random.default_rng(seed)
        return [seed]

    def __contains__(self, x):
        return self.contains(x)


class StandInBox(_Space):
    """A box in R^shape with per-element bounds (Gymnasium's `Box`, reduced)."""

    def __init__(self, low, high, shape, dtype=np.float32, seed=None):
        super().__init__(shape, dtype, seed)
        self.low = np.broadcast_to(np.asarray(low, dtype=self.dtype), self.shape).copy()
        self.high = np.broadcast_to(np.asarray(high, dtype=self.dtype), self.shape).copy()

    def sample(self):
        if self.dtype.kind in "iub":
            return self._np_random.integers(self.low, self.high, endpoint=True).astype(self.dtype)
        low = np.where(np.isfinite(self.low), self.low, -1.0)
        high = np.where(np.isfinite(self.high), self.high, 1.0)
        return self._np_random.uniform(low, high).astype(self.dtype)

    def contains(self, x):
        x = np.asarray(x)
        if x.shape != self.shape or not np.can_cast(x.dtype, self.dtype):
            return False
        return bool(np.all(x >= self.low) and np.all(x <= self.high))

    def __repr__(self):
        return f"Box({self.low.min()}, {self.high.max()}, {self.shape}, {self.dtype})"

    def __eq__(self, other):
        return (isinstance(other, StandInBox) and self.shape == other.shape
                and self.dtype == other.dtype and np.array_equal(self.low, other.low)
                and np.array_equal(self.high, other.high))


class StandInDict:
    """Named sub-spaces (Gymnasium's `Dict`, reduced)."""

    def __init__(self, spaces, seed=None):
        self.spaces = dict(spaces)
        self.shape = None
        self.dtype = None
        self.seed(seed)

    def seed(self, seed=None):
        for k, s in enumerate(self.spaces.values()):
            s.seed(None if seed is None else seed + k)
        return [seed]

    def sample(self):
        return {k: s.sample() for k, s in self.spaces.items()}

    def contains(self, x):
        return (isinstance(x, dict) and x.keys() == self.spaces.keys()
                and all(self.spaces[k].contains(v) for k, v in x.items()))

    def __contains__(self, x):
        return self.contains(x)

    def __getitem__(self, key):
        return self.spaces[key]

    def __repr__(self):
        return "Dict(" + ", ".join(f"{k}: {v!r}" for k, v in self.spaces.items()) + ")"


def box(low, high, shape, dtype=np.float32):
    """A Gymnasium Box when Gymnasium is importable, else a StandInBox."""
    if HAVE_GYMNASIUM:
        return _gym_spaces.Box(low=low, high=high, shape=tuple(shape), dtype=dtype)
    return StandInBox(low, high, shape, dtype)


def dict_space(spaces):
    """A Gymnasium Dict when Gymnasium is importable, else a StandInDict."""
    if HAVE_GYMNASIUM:
        return _gym_spaces.Dict(spaces)
    return StandInDict(spaces)
