"""The random numbers of the compiled particle kernels: xoshiro256++ and a 256-layer ziggurat.

* **Bits**: xoshiro256++ of Blackman and Vigna ("Scrambled linear pseudorandom number
  generators", ACM TOMS 2021): a state of four 64-bit words (never all zero), period 2^256 - 1,
  one 64-bit output per step.
* **Uniform** in [0, 1): the top 53 bits of one output times 2^-53 (every double k 2^-53).
* **Normal** N(0, 1): the ziggurat of Marsaglia and Tsang ("The ziggurat method for generating
  random variables", J. Stat. Softw. 2000) with 256 layers of equal area V and float64 tables,
  as in Doornik ("An improved ziggurat method to generate normal random samples", 2005): one
  output gives the layer (8 bits), the sign (1 bit) and a 52-bit abscissa; an abscissa inside
  the layer's rectangle under the curve is returned at once (98.5% of draws), one in a
  wedge is accepted against exp(-x^2 / 2) with a second uniform, and the base layer's tail
  beyond R is drawn by Marsaglia's exponential rejection ("Generating a variable from the
  tail of the normal distribution", Technometrics 1964).

A stream is a row ``s`` of four uint64 words; the kernels advance it in place, so one stream
continues across calls.  The rows of one task come from
:meth:`repro.particles.rng.Streams.chunk_states`, one per chunk of agents, each seeded from its
own :class:`numpy.random.SeedSequence` (:func:`seed_state`).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

#: the base abscissa of the 256-layer normal ziggurat (the rightmost layer edge)
R = 3.6541528853610088
#: layers of the ziggurat (the low 8 bits of an output pick one)
LAYERS = 256
#: a fixed state used in place of the all-zero one, which xoshiro never leaves
NONZERO = np.array([0x9E3779B97F4A7C15, 0xBF58476D1CE4E5B9, 0x94D049BB133111EB, 0x2545F4914F6CDD1D], np.uint64)

_M52 = float(1 << 52)


def _density(x: float) -> float:
    return math.exp(-0.5 * x * x)


def layer_area(r: float = R) -> float:
    """V(r) = r f(r) + int_r^inf f: the area of the base layer (rectangle plus tail), f = exp(-x^2/2)."""
    return r * _density(r) + math.sqrt(math.pi / 2.0) * math.erfc(r / math.sqrt(2.0))


def layer_edges(r: float = R, layers: int = LAYERS) -> np.ndarray:
    """x_1 < ... < x_{L-1} = r: layer i is the rectangle [0, x_i] x [f(x_i), f(x_{i-1})] of area V
    (x_{i-1} = f^-1(f(x_i) + V / x_i)); x_0 = V / f(r) is the width of the base layer."""
    v = layer_area(r)
    x = np.empty(layers)
    x[layers - 1] = r
    for i in range(layers - 1, 1, -1):
        x[i - 1] = math.sqrt(-2.0 * math.log(v / x[i] + _density(x[i])))
    x[0] = v / _density(r)
    return x


def ziggurat_tables(r: float = R, layers: int = LAYERS) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(k, w, f) of the sampler: a 52-bit abscissa j of layer i is x = j w[i] (w[i + L] = -w[i]: the sign
    bit picks the half of w); it lies under the curve for sure when j < k[i]; f[i] = f(x_i) (f[0] = 1, the
    top of the top layer)."""
    x = layer_edges(r, layers)
    k = np.empty(layers, np.int64)
    k[0] = int(r / x[0] * _M52)  # the base: the rectangle [0, r] of the width x_0
    k[1] = 0  # the top layer has no part fully under the curve
    k[2:] = (x[1:-1] / x[2:] * _M52).astype(np.int64)
    w = np.concatenate([x, -x]) / _M52
    f = np.exp(-0.5 * x * x)
    f[0] = 1.0
    return k, w, f


_K, _W, _F = ziggurat_tables()


def seed_state(seq: np.random.SeedSequence) -> np.ndarray:
    """The four-word state of one stream: ``seq.generate_state(4, np.uint64)`` (never all zero)."""
    s = seq.generate_state(4, np.uint64)
    return NONZERO.copy() if not s.any() else s


# ------------------------------------------------------------------ compiled core ----
# The step functions take the state as four uint64 words and return (draw, s0, s1, s2, s3), so that
# a kernel can keep a stream in registers over a loop; ``next_u64``, ``uniform`` and ``normal`` read
# and write a state row instead.

@nb.njit(cache=True, inline="always")
def _rotl(x, k):
    return (x << np.uint64(k)) | (x >> np.uint64(64 - k))


@nb.njit(cache=True, inline="always")
def step_u64(s0, s1, s2, s3):
    """One xoshiro256++ output and the next state."""
    out = _rotl(s0 + s3, 23) + s0
    t = s1 << np.uint64(17)
    s2 ^= s0
    s3 ^= s1
    s1 ^= s2
    s0 ^= s3
    s2 ^= t
    return out, s0, s1, s2, _rotl(s3, 45)


@nb.njit(cache=True, inline="always")
def step_uniform(s0, s1, s2, s3):
    """A double in [0, 1): the top 53 bits of one output times 2^-53; and the next state."""
    u, s0, s1, s2, s3 = step_u64(s0, s1, s2, s3)
    return np.float64(np.int64(u >> np.uint64(11))) * (1.0 / 9007199254740992.0), s0, s1, s2, s3


@nb.njit(cache=True, inline="always")
def step_ziggurat(s0, s1, s2, s3, k, w, f):
    """A normal draw by the ziggurat of the tables (k, w, f) (``ziggurat_tables``); and the next state.

    One output u: the layer i = u mod 256, the sign bit 8 (w[u mod 512] carries it), the abscissa j its
    bits 9 .. 60."""
    while True:
        u, s0, s1, s2, s3 = step_u64(s0, s1, s2, s3)
        i = np.int64(u & np.uint64(0xFF))
        j = np.int64((u >> np.uint64(9)) & np.uint64(0xFFFFFFFFFFFFF))
        x = np.float64(j) * w[np.int64(u & np.uint64(0x1FF))]
        if j < k[i]:
            return x, s0, s1, s2, s3
        if i == 0:  # the tail beyond r: r + E / r with E ~ Exp(1), kept with probability exp(-E^2 / (2 r^2))
            r = w[f.shape[0] - 1] * 4503599627370496.0
            while True:
                a, s0, s1, s2, s3 = step_uniform(s0, s1, s2, s3)
                b, s0, s1, s2, s3 = step_uniform(s0, s1, s2, s3)
                e = -np.log1p(-a) / r
                y = -np.log1p(-b)
                if y + y > e * e:
                    return (r + e if x >= 0.0 else -(r + e)), s0, s1, s2, s3
        a, s0, s1, s2, s3 = step_uniform(s0, s1, s2, s3)
        if f[i] + a * (f[i - 1] - f[i]) < np.exp(-0.5 * x * x):  # a wedge
            return x, s0, s1, s2, s3


@nb.njit(cache=True, inline="always")
def step_normal(s0, s1, s2, s3):
    """A standard normal double and the next state."""
    return step_ziggurat(s0, s1, s2, s3, _K, _W, _F)


@nb.njit(cache=True, inline="always")
def next_u64(s):
    """One xoshiro256++ output; advances the state row ``s`` (4 uint64) in place."""
    u, s[0], s[1], s[2], s[3] = step_u64(s[0], s[1], s[2], s[3])
    return u


@nb.njit(cache=True, inline="always")
def uniform(s):
    """A double in [0, 1) from the state row ``s``."""
    u, s[0], s[1], s[2], s[3] = step_uniform(s[0], s[1], s[2], s[3])
    return u


@nb.njit(cache=True, inline="always")
def normal(s):
    """A standard normal double from the state row ``s``."""
    z, s[0], s[1], s[2], s[3] = step_normal(s[0], s[1], s[2], s[3])
    return z


@nb.njit(cache=True)
def fill_normal(s, out):
    """out[:] = normal draws from the state row ``s``."""
    s0, s1, s2, s3 = s[0], s[1], s[2], s[3]
    for n in range(out.shape[0]):
        out[n], s0, s1, s2, s3 = step_normal(s0, s1, s2, s3)
    s[0], s[1], s[2], s[3] = s0, s1, s2, s3


@nb.njit(cache=True)
def fill_ziggurat(s, out, k, w, f):
    """out[:] = normal draws from ``s`` by the tables (k, w, f) (slower: the tables are not constants)."""
    s0, s1, s2, s3 = s[0], s[1], s[2], s[3]
    for n in range(out.shape[0]):
        out[n], s0, s1, s2, s3 = step_ziggurat(s0, s1, s2, s3, k, w, f)
    s[0], s[1], s[2], s[3] = s0, s1, s2, s3


@nb.njit(cache=True)
def fill_uniform(s, out):
    s0, s1, s2, s3 = s[0], s[1], s[2], s[3]
    for n in range(out.shape[0]):
        out[n], s0, s1, s2, s3 = step_uniform(s0, s1, s2, s3)
    s[0], s[1], s[2], s[3] = s0, s1, s2, s3


@nb.njit(cache=True)
def fill_u64(s, out):
    s0, s1, s2, s3 = s[0], s[1], s[2], s[3]
    for n in range(out.shape[0]):
        out[n], s0, s1, s2, s3 = step_u64(s0, s1, s2, s3)
    s[0], s[1], s[2], s[3] = s0, s1, s2, s3


class Xoshiro256:
    """A Python handle on one stream (a state row, advanced in place) with the kernels' draws."""

    def __init__(self, state: np.ndarray) -> None:
        if state.dtype != np.uint64 or state.shape != (4,) or not state.flags.c_contiguous:
            raise ValueError("a xoshiro256++ state is a contiguous row of 4 uint64 words")
        if not state.any():
            raise ValueError("the all-zero state is not a xoshiro256++ state")
        self.state = state

    def integers(self, size: int) -> np.ndarray:
        """``size`` raw 64-bit outputs."""
        out = np.empty(int(size), np.uint64)
        fill_u64(self.state, out)
        return out

    def random(self, size: int, out: np.ndarray | None = None) -> np.ndarray:
        """``size`` uniform doubles in [0, 1) (written into ``out`` if given)."""
        out = np.empty(int(size)) if out is None else out[:size]
        fill_uniform(self.state, out)
        return out

    def standard_normal(self, size: int, tables: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
                        out: np.ndarray | None = None) -> np.ndarray:
        """``size`` standard normal doubles (written into ``out`` if given; by other ziggurat ``tables`` if given)."""
        out = np.empty(int(size)) if out is None else out[:size]
        if tables is None:
            fill_normal(self.state, out)
        else:
            fill_ziggurat(self.state, out, *tables)
        return out


__all__ = ["R", "LAYERS", "NONZERO", "layer_area", "layer_edges", "ziggurat_tables", "seed_state", "step_u64",
           "step_uniform", "step_ziggurat", "step_normal", "next_u64", "uniform", "normal", "fill_normal",
           "fill_ziggurat", "fill_uniform", "fill_u64", "Xoshiro256"]
