"""Band-limited white noise on its own clock (like Simulink's "Band-Limited White Noise").

Simulink's block outputs a piecewise-constant signal: sample ``k`` is held on
``[t0 + k*Ts, t0 + (k+1)*Ts)`` and has the value ``sqrt(Cov/Ts) * N(0, 1)``, so that
the held signal approximates continuous white noise of (two-sided) intensity
``Cov`` (its PSD is ``Cov * sinc^2(w Ts / 2)``, flat for ``w << 2/Ts``). The sample
variance is therefore ``Cov/Ts``. (The paper's listing: waves ``Cov = 1e-5``,
wind gusts ``Cov = 1e-4``, both ``Ts = 0.5`` s and both ``seed = 23341``.)

Here the samples are drawn *sequentially* from
``numpy.random.Generator(PCG64(seed))`` as the clock passes sample boundaries, so
sample ``k`` depends only on ``(seed, k)`` and never on how a host splits time into
steps. Numpy's generator is not Simulink's, so a seed does not reproduce Simulink's
realisation, only its statistics. Two instances with the same seed give the same
sequence of standard normals (as the listing's wind and wave blocks do): callers that
want independent processes must pass different seeds.

The clock origin is the ``t0`` given to :meth:`reset` (Simulink: the start time).
"""
from __future__ import annotations

import math

import numpy as np

#: Relative tolerance (in units of Ts) for deciding that a time is on a boundary.
#: ``0.1 + 0.1 + 0.1 + 0.1 + 0.1 = 0.49999999999999994`` must count as ``0.5``, and
#: hosts that accumulate time (ecos: t += h) drift by more than 1e-9 Ts over a
#: 3000 s run (measured: a gust sample taken one sample late at t = 1754.5 s).
BOUNDARY_TOLERANCE = 1e-6


def sample_index(t: float, t0: float, sample_time: float) -> int:
    """Index ``k`` of the sample held at time ``t`` (right-continuous, k >= 0)."""
    k = math.floor((t - t0) / sample_time + BOUNDARY_TOLERANCE)
    return k if k > 0 else 0


def _generator_state_to_json(gen: np.random.Generator) -> dict:
    s = gen.bit_generator.state
    return {
        "bit_generator": s["bit_generator"],
        "state": str(s["state"]["state"]),
        "inc": str(s["state"]["inc"]),
        "has_uint32": int(s["has_uint32"]),
        "uinteger": int(s["uinteger"]),
    }


def _generator_from_json(d: dict) -> np.random.Generator:
    if d["bit_generator"] != "PCG64":
        raise ValueError(f"unsupported bit generator {d['bit_generator']!r}")
    gen = np.random.Generator(np.random.PCG64(0))
    gen.bit_generator.state = {
        "bit_generator": "PCG64",
        "state": {"state": int(d["state"]), "inc": int(d["inc"])},
        "has_uint32": int(d["has_uint32"]),
        "uinteger": int(d["uinteger"]),
    }
    return gen


class BandLimitedWhiteNoise:
    """Piecewise-constant Gaussian noise, sample variance ``covariance/sample_time``.

    ``value_at(t)`` advances the internal clock up to ``t`` (forward only; a time
    before the current sample restarts from ``t0`` and replays, which gives the same
    values) and returns the held value. ``normal`` is the current standard-normal
    draw (``value = scale * normal``) for callers that want unit-variance noise.
    """

    def __init__(self, covariance: float, sample_time: float, seed: int, t0: float = 0.0):
        if not (covariance >= 0.0) or not math.isfinite(covariance):
            raise ValueError(f"covariance must be finite and >= 0, got {covariance!r}")
        if not (sample_time > 0.0) or not math.isfinite(sample_time):
            raise ValueError(f"sample_time must be finite and > 0, got {sample_time!r}")
        self.covariance = float(covariance)
        self.sample_time = float(sample_time)
        self.seed = int(seed)
        self.scale = math.sqrt(self.covariance / self.sample_time)
        self.reset(t0)

    # -- clock --------------------------------------------------------------------
    def reset(self, t0: float = 0.0) -> None:
        self.t0 = float(t0)
        self._gen = np.random.Generator(np.random.PCG64(self.seed))
        self.k = 0
        self.normal = float(self._gen.standard_normal())

    @property
    def value(self) -> float:
        return self.scale * self.normal

    @property
    def variance(self) -> float:
        """Variance of one sample, ``covariance / sample_time``."""
        return self.covariance / self.sample_time

    def sample_start(self, k: int | None = None) -> float:
        return self.t0 + (self.k if k is None else k) * self.sample_time

    def index_at(self, t: float) -> int:
        return sample_index(t, self.t0, self.sample_time)

    def step(self) -> float:
        """Move to the next sample and return its value."""
        self.k += 1
        self.normal = float(self._gen.standard_normal())
        return self.value

    def advance_to_index(self, k: int) -> None:
        if k < self.k:
            self.reset(self.t0)
        n = k - self.k
        if n > 0:
            if n > 1:
                self._gen.standard_normal(n - 1)  # same stream as n single draws
            self.normal = float(self._gen.standard_normal())
            self.k = k

    def value_at(self, t: float) -> float:
        k = sample_index(t, self.t0, self.sample_time)
        if k != self.k:
            self.advance_to_index(k)
        return self.scale * self.normal  # self.value

    # -- state --------------------------------------------------------------------
    def get_state(self) -> dict:
        return {
            "t0": self.t0,
            "k": self.k,
            "normal": self.normal,
            "generator": _generator_state_to_json(self._gen),
        }

    def set_state(self, state: dict) -> None:
        self.t0 = float(state["t0"])
        self.k = int(state["k"])
        self.normal = float(state["normal"])
        self._gen = _generator_from_json(state["generator"])
