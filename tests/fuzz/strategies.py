"""Adversarial argument values, the tiny worlds the fuzz cases share, and case generation.

A *spec* describes one public callable: its arguments, each with a valid value (computed
from a small shared world) and a *kind* that yields bad values for it. A drawn *case* keeps
every argument valid except zero, one or two perturbed ones. Each bad value is a triple
``(value, must_raise, names)``: ``must_raise`` says that no valid result exists for it (a
result would be a silent cast or an accepted invalid input); ``names`` are the words an
error message may use to name it besides the argument itself (``"*"``: any argument of the
call, for values that are only wrong relative to another argument).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from hypothesis import strategies as st

OMIT = type("Omit", (), {"__repr__": lambda self: "<omitted>"})()
"""The valid value of an optional argument left out of the call."""

STRINGS = ("false", "no", "10", "", "0.5", "nan", "True")


class Opaque:
    """An object of no type the library knows, with a stable repr."""

    def __repr__(self) -> str:
        return "Opaque()"


NON_NUMBERS = (*STRINGS, 1 + 2j, [], {}, {"a": 1}, [1, [2]], Opaque(), b"1")
NON_FINITE = (math.nan, math.inf, -math.inf)
HUGE_INTS = (2**64, 10**30, -(10**30))


def bad(invalid=(), edge=(), names=()) -> st.SearchStrategy:
    """Values that must raise and values that may either raise cleanly or work."""
    pools = []
    if invalid:
        pools.append(st.sampled_from(list(invalid)).map(lambda v: (v, True, tuple(names))))
    if edge:
        pools.append(st.sampled_from(list(edge)).map(lambda v: (v, False, tuple(names))))
    return st.one_of(pools)


def int_kind(low=1, *, nullable=False, high=None, huge=True) -> st.SearchStrategy:
    """An integer argument ``>= low`` (and ``<= high``), optionally None.

    ``huge=False`` for iteration counts, where a huge value is valid and merely slow.
    """
    invalid = [low - 1, low - 2, -(2**40), low + 0.5, 2.5, np.float64(low + 1.5), True, False]
    invalid += [*NON_FINITE, *NON_NUMBERS, np.array([low + 1])]
    if high is not None:
        invalid += [high + 1, high + 10]
    if not nullable:
        invalid.append(None)
    edge = [float(low + 1), np.int64(low + 1), *(HUGE_INTS if huge else ())]
    return bad(invalid, edge)


def index_kind(n: int, *, nullable=False) -> st.SearchStrategy:
    """An index into something of length ``n``: ``-1`` must not wrap to the last entry."""
    invalid = [-1, -n, n, n + 5, 0.5, 1.5, True, False, "0", "1", *NON_FINITE, 2**64, 1j]
    invalid += [Opaque(), {}, b"0"]
    if not nullable:
        invalid.append(None)
    return bad(invalid, [np.int64(0), [0], np.array(0), float(n - 1)])


def float_kind(low=None, high=None, *, low_open=False, high_open=False, nullable=False,
               inf_ok=False) -> st.SearchStrategy:  # fmt: skip
    """A real number in a range (open or closed at each end)."""
    invalid = [math.nan, *NON_NUMBERS, True, False, [0.5], np.array([0.5])]
    if not inf_ok:
        invalid += [math.inf, -math.inf]
    if low is not None:
        invalid += [low - 0.5, -1e300] + ([low] if low_open else [])
    if high is not None:
        invalid += [high + 0.5, 1e300] + ([high] if high_open else [])
    if not nullable:
        invalid.append(None)
    edge = [1e-300, 1e300, np.float32(0.5), 1, 0.0, 1.0]
    inside = [v for v in edge if _in_range(v, low, high, low_open, high_open)]
    return bad(invalid, inside)


def _in_range(v, low, high, low_open, high_open) -> bool:
    if low is not None and (v < low or (low_open and v == low)):
        return False
    return not (high is not None and (v > high or (high_open and v == high)))


def bool_kind(*, nullable=False) -> st.SearchStrategy:
    """A flag: the strings "false" and "no" must not read as True."""
    invalid = ["false", "no", "true", "", "0", 2, -1, 0.5, math.nan, [], Opaque()]
    return bad(invalid + ([] if nullable else [None]), [0, 1, np.bool_(True)])


def choice_kind(options, *, nullable=False) -> st.SearchStrategy:
    """One of a few names."""
    first = options[0]
    invalid = ["", "nope", first.upper() + "x", 1, True, [first], b"x", Opaque(), math.nan]
    return bad(invalid + ([] if nullable else [None]), [])


def rng_kind() -> st.SearchStrategy:
    """A seed or a Generator."""
    invalid = ["1", "false", 1.5, -1, -(2**40), True, False, math.nan, math.inf, {}, 1j]
    invalid += [Opaque(), {"a": 1}, b"1"]
    edge = [None, 0, 2**64, np.int64(5), np.random.SeedSequence(3), [1, 2]]
    generators = st.integers(0, 2**32).map(lambda v: (np.random.default_rng(v), False, ()))
    return st.one_of(bad(invalid, edge), generators)


def array_kind(valid, *, nullable=False, names=(), rank_ok=()) -> st.SearchStrategy:
    """Bad versions of a valid float array: NaN, inf, wrong shape, rank or dtype, empty."""
    a = np.asarray(valid, dtype=float)
    invalid = [None] if not nullable else []
    invalid += ["a", Opaque(), {"a": 1}, a.astype(complex) + 1j, a.astype(str)]
    invalid += [np.array([[1.0, 2.0], [3.0]], dtype=object), np.full(a.shape, None, dtype=object)]
    if a.size:
        for value in NON_FINITE:
            broken = a.copy()
            broken.flat[a.size // 2] = value
            invalid.append(broken)
    shapes = [np.zeros(0)]  # wrong only relative to other arguments: any may be named
    if a.ndim:
        shapes += [a[:-1], np.concatenate([a, a[:1]]), np.float64(1.0)]
    if a.ndim + 1 not in rank_ok:
        shapes.append(a[..., None])
    if a.ndim >= 2 and a.ndim - 1 not in rank_ok:
        shapes.append(a[0])
    edge = [a * 1e300, a * 1e-300, a.tolist(), a.astype(np.float32), -a, np.zeros_like(a)]
    edge += [a > a.mean(), np.round(a).astype(int)]
    return st.one_of(bad(invalid, edge, names), bad([], shapes, names=(*names, "*")))


def policy_kind(valid, names=()) -> st.SearchStrategy:
    """Bad versions of a valid stochastic policy."""
    p = np.asarray(valid, dtype=float)
    extra = [p * 2, -p, np.zeros_like(p), p - p.mean() * 0.5 + 0.01]
    return st.one_of(array_kind(p, names=names), bad(extra, [], names))


def mdp_kind(other=None) -> st.SearchStrategy:
    """Things that are not the MDP (and, if given, an MDP of the wrong size)."""
    invalid = [None, "mdp", 3, {}, np.zeros((3, 3)), Opaque(), [1, 2]]
    pools = [bad(invalid)]
    if other is not None:
        pools.append(bad([other], [], names=("*",)))
    return st.one_of(pools)


def sequence_kind(items: list, *, empty_ok=False, names=(), nullable=False) -> st.SearchStrategy:
    """Bad sequences: wrong types, None entries, and each of ``items`` (themselves invalid)."""
    invalid = [] if nullable else [None]
    invalid += ["x", 1, [None], [1.0], ["x"], [Opaque()], Opaque(), {"a": 1}, *items]
    return bad(invalid + ([] if empty_ok else [[]]), [[]] if empty_ok else [], names)


def json_values(max_leaves=8) -> st.SearchStrategy:
    """Any JSON value (and Python floats that JSON cannot hold)."""
    leaves = st.one_of(
        st.none(), st.booleans(), st.integers(-(2**70), 2**70), st.floats(allow_nan=True),
        st.text(max_size=6), st.sampled_from(["equal", "skip", "choice", "order"]),
    )  # fmt: skip
    return st.recursive(
        leaves,
        lambda inner: (
            st.lists(inner, max_size=4)
            | st.dictionaries(
                st.sampled_from(["choice", "order", "bad", "stop", "path", "skip"])
                | st.text(max_size=4),
                inner,
                max_size=3,
            )
        ),
        max_leaves=max_leaves,
    )


# --- specs and cases -----------------------------------------------------------------------


@dataclass(frozen=True)
class Arg:
    """One argument: its valid value (or a function of the world) and its kind.

    ``kind`` is a strategy of bad triples or a function of (world, valid value) returning one;
    ``kind=None`` marks an argument that is never perturbed (the object a method is on).
    """

    name: str
    valid: object = OMIT
    kind: object = None
    aliases: tuple = ()


@dataclass(frozen=True)
class Spec:
    """A public callable and its arguments; ``call(**kwargs)`` makes the call."""

    name: str
    layer: str
    args: tuple
    call: Callable
    examples: int = 30
    requires: tuple = ()
    check: Callable | None = None  # result invariants: returns a complaint or None


@dataclass
class Case:
    """One drawn call: the arguments and which of them were perturbed."""

    spec: Spec
    kwargs: dict
    perturbed: dict = field(default_factory=dict)  # name -> (value, must_raise, names)

    def __repr__(self) -> str:
        shown = ", ".join(f"{k}={short(v)}" for k, v in self.kwargs.items() if k in self.perturbed)
        return f"{self.spec.name}({shown or 'valid arguments'})"


def short(value) -> str:
    """A repr of at most 160 characters; arrays as shape, dtype and their first entries."""
    if isinstance(value, np.ndarray):
        head = np.array2string(value.ravel()[:4], precision=3, separator=",")
        return f"array(shape={value.shape}, dtype={value.dtype}, first={head})"
    text = repr(value)
    return text if len(text) <= 160 else text[:157] + "..."


SPECS: dict[str, Spec] = {}


def spec(layer: str, name: str, args, call, **options) -> Spec:
    """Register a spec."""
    SPECS[name] = Spec(name, layer, tuple(args), call, **options)
    return SPECS[name]


def available(s: Spec) -> bool:
    """Whether every dotted name the spec needs exists in the imported rewardlearn."""
    import rewardlearn as rl

    for dotted in s.requires:
        target = rl
        for part in dotted.split("."):
            target = getattr(target, part, None)
            if target is None:
                return False
    return True


def resolve(value, world):
    """A valid value given literally or as a function of the world."""
    return value(world) if callable(value) and not isinstance(value, type) else value


@st.composite
def cases(draw, s: Spec, world_factory=None) -> Case:
    """A call of ``s`` with zero, one or two perturbed arguments."""
    from fuzz_world import world as default_world

    w = (world_factory or default_world)()
    perturbable = [i for i, a in enumerate(s.args) if a.kind is not None]
    mode = draw(st.sampled_from(["one", "one", "one", "one", "two", "none"]))
    chosen: set[int] = set()
    if perturbable and mode != "none":
        chosen.add(perturbable[draw(st.integers(0, len(perturbable) - 1))])
        if mode == "two" and len(perturbable) > 1:
            chosen.add(perturbable[draw(st.integers(0, len(perturbable) - 1))])
    kwargs, perturbed = {}, {}
    for i, a in enumerate(s.args):
        valid = resolve(a.valid, w)
        if isinstance(valid, st.SearchStrategy):
            valid = draw(valid)
        if i in chosen:
            kind = a.kind(w, valid) if callable(a.kind) else a.kind
            value, must_raise, names = draw(kind)
            names = (*names, *a.aliases, a.name)
            if "*" in names:
                names = (
                    *names,
                    *(b.name for b in s.args),
                    *(x for b in s.args for x in b.aliases),
                    *w.paths,
                )
            perturbed[a.name] = (value, must_raise, names)
            kwargs[a.name] = value
        elif valid is not OMIT:
            kwargs[a.name] = valid
    return Case(s, kwargs, perturbed)


@functools.cache
def layer_specs(layer: str) -> tuple[Spec, ...]:
    """Every registered spec of a layer (after importing the spec modules)."""
    import fuzz_specs  # noqa: F401  (registers the specs)

    return tuple(s for s in SPECS.values() if s.layer == layer)


ITER = int_kind(1, huge=False)
ITER0 = int_kind(0, huge=False)
ITER_OPT = int_kind(1, nullable=True, huge=False)
ITER0_OPT = int_kind(0, nullable=True, huge=False)
"""Iteration counts: a huge one is valid (and slow), so none is drawn."""
