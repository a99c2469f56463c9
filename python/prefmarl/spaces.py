"""Observation and action spaces: Gymnasium's when it is importable, otherwise minimal stand-ins
with the attributes and methods the parallel API uses (shape, dtype, n, low, high, sample,
contains, seed)."""

import numpy as np

try:
    import gymnasium as _gymnasium
except ImportError:  # Gymnasium is not in Debian; the stand-ins below take its place.
    _gymnasium = None


class Space:
    """What Box and Discrete share: a random generator for sample(), seeded by seed()."""

    def __init__(self, shape, dtype, seed=None):
        self.shape = tuple(shape)
        self.dtype = np.dtype(dtype)
        self._np_random = None
        if seed is not None:
            self.seed(seed)

    @property
    def np_random(self):
        if self._np_random is None:
            self.seed()
        return self._np_random

    def seed(self, seed=None):
        """Seeds sample(); returns the seed as a list, as Gymnasium does."""
        self._np_random = np.random.default_rng(seed)
        return [seed]

    def __contains__(self, x):
        return self.contains(x)


class Box(Space):
    """Arrays of `shape` and `dtype` with every element in [low, high]."""

    def __init__(self, low, high, shape, dtype=np.float32, seed=None):
        super().__init__(shape, dtype, seed)
        self.low = np.full(self.shape, low, dtype=self.dtype)
        self.high = np.full(self.shape, high, dtype=self.dtype)

    def sample(self):
        # Unbounded sides are sampled from a normal (or exponential) distribution, as in Gymnasium.
        low, high = self.low.astype(np.float64), self.high.astype(np.float64)
        sample = self.np_random.normal(size=self.shape)
        bounded = np.isfinite(low) & np.isfinite(high)
        sample[bounded] = self.np_random.uniform(low[bounded], high[bounded])
        only_low = np.isfinite(low) & ~np.isfinite(high)
        sample[only_low] = low[only_low] + self.np_random.exponential(size=int(only_low.sum()))
        only_high = ~np.isfinite(low) & np.isfinite(high)
        sample[only_high] = high[only_high] - self.np_random.exponential(size=int(only_high.sum()))
        return sample.astype(self.dtype)

    def contains(self, x):
        x = np.asarray(x)
        return bool(
            x.shape == self.shape
            and np.can_cast(x.dtype, self.dtype)
            and np.all(x >= self.low)
            and np.all(x <= self.high)
        )

    def __eq__(self, other):
        return (
            isinstance(other, Box)
            and self.shape == other.shape
            and self.dtype == other.dtype
            and np.array_equal(self.low, other.low)
            and np.array_equal(self.high, other.high)
        )

    def __repr__(self):
        return f"Box({self.low.min()}, {self.high.max()}, {self.shape}, {self.dtype})"


class Discrete(Space):
    """The integers start, ..., start + n - 1."""

    def __init__(self, n, seed=None, start=0):
        super().__init__((), np.int64, seed)
        self.n = np.int64(n)
        self.start = np.int64(start)

    def sample(self):
        return np.int64(self.start + self.np_random.integers(self.n))

    def contains(self, x):
        if isinstance(x, (int, np.integer)):
            value = int(x)
        elif isinstance(x, np.ndarray) and x.shape == () and np.issubdtype(x.dtype, np.integer):
            value = int(x)
        else:
            return False
        return bool(self.start <= value < self.start + self.n)

    def __eq__(self, other):
        return isinstance(other, Discrete) and self.n == other.n and self.start == other.start

    def __repr__(self):
        return f"Discrete({self.n})" if self.start == 0 else f"Discrete({self.n}, start={self.start})"


def box(low, high, shape, dtype=np.float32):
    """Gymnasium's Box when it is importable, else the stand-in."""
    if _gymnasium is not None:
        return _gymnasium.spaces.Box(low=low, high=high, shape=tuple(shape), dtype=dtype)
    return Box(low, high, shape, dtype)


def discrete(n):
    """Gymnasium's Discrete when it is importable, else the stand-in."""
    if _gymnasium is not None:
        return _gymnasium.spaces.Discrete(n)
    return Discrete(n)
