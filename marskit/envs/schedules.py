"""Observation-interval schedules: how many steps k pass before the agent sees the next state.

Every schedule draws k in 1..c_max from its own `np.random.Generator`, so the intervals are
reproducible from a seed and independent of the environment's own random stream. Random schedules
draw in blocks: one numpy call per block keeps sampling far below the cost of a physics step.
"""

from __future__ import annotations

import abc
import re
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from marskit.errors import ConfigError

MAX_INTERVAL = 10_000  # no schedule, trace or window spans more steps than this
SCHEDULE_FORMS = "constant:C, uniform:C_MAX, bernoulli:P:C_MAX or trace:FILE (or trace:3,5,2)"
_BLOCK = 1024
_DEFAULT_SEED = 0  # deterministic until the wrapper (or the user) re-seeds


class Schedule(abc.ABC):
    """A source of observation intervals k with 1 <= k <= c_max."""

    c_max: int

    @property
    @abc.abstractmethod
    def spec(self) -> str:
        """The string `parse_schedule` turns back into an equal schedule."""

    @abc.abstractmethod
    def seed(self, seed: int | None) -> None:
        """Restart the interval stream; the same seed gives the same intervals."""

    @abc.abstractmethod
    def sample(self) -> int:
        """The next interval k."""

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.spec!r})"


class _BlockSampled(Schedule):
    """Shared machinery for random schedules: a seeded generator and a block of drawn intervals."""

    def __init__(self, seed: int | None) -> None:
        self._block: list[int] = []
        self._next = 0
        self.seed(seed)

    def seed(self, seed: int | None) -> None:
        self._rng = np.random.default_rng(seed)
        self._block = []
        self._next = 0

    def sample(self) -> int:
        if self._next >= len(self._block):
            # tolist() once per block, so each sample is a plain int without numpy overhead
            self._block = self._draw(self._rng, _BLOCK).tolist()
            self._next = 0
        k = self._block[self._next]
        self._next += 1
        return k

    @abc.abstractmethod
    def _draw(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """n intervals at once."""


class Constant(Schedule):
    """k = c at every decision: the paper's constant-interval setting (c = 8 by default there)."""

    def __init__(self, c: int) -> None:
        self.c_max = _positive_int(c, "constant interval c")

    @property
    def spec(self) -> str:
        return f"constant:{self.c_max}"

    def seed(self, seed: int | None) -> None:
        """Nothing to restart; accepted so every schedule is seeded the same way."""

    def sample(self) -> int:
        return self.c_max


class UniformRandom(_BlockSampled):
    """k uniform in 1..c_max: the paper's random-interval setting (c_max = 10 there)."""

    def __init__(self, c_max: int, seed: int | None = _DEFAULT_SEED) -> None:
        self.c_max = _positive_int(c_max, "uniform c_max")
        super().__init__(seed)

    @property
    def spec(self) -> str:
        return f"uniform:{self.c_max}"

    def _draw(self, rng: np.random.Generator, n: int) -> np.ndarray:
        return rng.integers(1, self.c_max + 1, size=n)


class BernoulliLoss(_BlockSampled):
    """Each next observation is lost with probability p: k is geometric from 1, capped at c_max.

    P(k = j) = p^(j-1) (1 - p) for j < c_max, and the remaining mass p^(c_max-1) sits on c_max
    (the interval cannot exceed the longest sequence the executor is given).
    """

    def __init__(self, p: float, c_max: int, seed: int | None = _DEFAULT_SEED) -> None:
        p = float(p)
        if not 0.0 <= p < 1.0:
            raise ConfigError(f"bernoulli loss probability must be in [0, 1), got {p}")
        self.p = p
        self.c_max = _positive_int(c_max, "bernoulli c_max")
        super().__init__(seed)

    @property
    def spec(self) -> str:
        return f"bernoulli:{self.p:g}:{self.c_max}"

    def _draw(self, rng: np.random.Generator, n: int) -> np.ndarray:
        return np.minimum(rng.geometric(1.0 - self.p, size=n), self.c_max)


class Trace(Schedule):
    """A recorded list of intervals, replayed in order and looped; `seed` rewinds it."""

    def __init__(self, intervals: Sequence[int], source: str | None = None) -> None:
        values = [_positive_int(k, "trace interval") for k in intervals]
        if not values:
            raise ConfigError("a trace needs at least one interval")
        self.intervals = values
        self.c_max = max(values)
        self._source = source
        self._next = 0

    @classmethod
    def from_file(cls, path: str | Path) -> Trace:
        """Intervals separated by whitespace, commas or newlines."""
        try:
            text = Path(path).read_text(encoding="utf-8")
        except OSError as exc:
            raise ConfigError(f"cannot read trace file {str(path)!r}: {exc.strerror}") from None
        except UnicodeDecodeError as exc:
            raise ConfigError(
                f"trace file {str(path)!r} is not UTF-8 text (byte {exc.start}): it must hold integers "
                "separated by spaces, commas or newlines"
            ) from None
        return cls(_parse_ints(text, f"trace file {str(path)!r}"), source=str(path))

    @property
    def spec(self) -> str:
        if self._source is not None:
            return f"trace:{self._source}"
        return "trace:" + ",".join(map(str, self.intervals))

    def seed(self, seed: int | None) -> None:
        self._next = 0

    def sample(self) -> int:
        k = self.intervals[self._next]
        self._next = (self._next + 1) % len(self.intervals)
        return k


def parse_schedule(spec: str) -> Schedule:
    """`constant:8`, `uniform:10`, `bernoulli:0.3:10`, `trace:FILE` (or an inline `trace:3,5,2`).

    Every refusal names the accepted forms, so a mistyped command-line option is fixed in one go.
    """
    try:
        return _parse(spec.strip())
    except ConfigError as exc:
        message = f"bad schedule {spec!r}: {exc}; accepted forms: {SCHEDULE_FORMS}"
        raise ConfigError(message) from None


def _parse(spec: str) -> Schedule:
    kind, _, rest = spec.partition(":")
    args = rest.split(":") if rest else []
    if kind == "constant" and len(args) == 1:
        return Constant(_number(args[0], int))
    if kind == "uniform" and len(args) == 1:
        return UniformRandom(_number(args[0], int))
    if kind == "bernoulli" and len(args) == 2:
        return BernoulliLoss(_number(args[0], float), _number(args[1], int))
    if kind == "trace" and rest:
        return _parse_trace(rest)
    raise ConfigError("unknown kind or wrong number of fields")


def _number(text: str, kind: type[int] | type[float]) -> int | float:
    try:
        return kind(text)
    except ValueError:
        expected = "an integer" if kind is int else "a number"
        raise ConfigError(f"{text!r} is not {expected}") from None


def _parse_trace(rest: str) -> Trace:
    # A file wins; an inline list is accepted so that an in-memory Trace has a spec too.
    if Path(rest).exists() or not re.fullmatch(r"[\d,\s]+", rest):
        return Trace.from_file(rest)
    return Trace(_parse_ints(rest, "inline trace"))


def _parse_ints(text: str, what: str) -> list[int]:
    tokens = [t for t in re.split(r"[\s,]+", text) if t]
    try:
        return [int(t) for t in tokens]
    except ValueError:
        message = f"{what} must hold integers separated by spaces, commas or newlines"
        raise ConfigError(message) from None


def _positive_int(value: int, what: str) -> int:
    try:
        ok = not isinstance(value, bool) and int(value) == value and value >= 1
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise ConfigError(f"{what} must be an integer >= 1, got {value!r}")
    if value > MAX_INTERVAL:
        raise ConfigError(f"{what} must be at most {MAX_INTERVAL:,} steps, got {value}")
    return int(value)
