"""The experiments a sweep can run, registered where they are defined.

An experiment is a function ``run(seed, **parameters) -> rows`` (dicts with the same keys
and an int ``step``), deterministic given the seed; its parameters have defaults and checks
(:class:`Parameter`), so a sweep file is checked before anything runs.

- ``irl``: a named IRL estimator of :mod:`rewardlearn.algorithms` on a planted-reward
  world of the :mod:`rewardlearn.envs` registry; one row per number of demonstrations
  (1, 2, 4, ..., ``demos``): nEVD and EVD (Levine et al. 2011), the policy loss
  (Ramachandran & Amir 2007) and the alignment of the learned weights.
- ``active``: alignment against queries (:mod:`rewardlearn.active.experiment`) on one seed,
  Driver or a grid world; one row per answered query.
- ``teaching``: SCOT (Brown & Niekum 2019) or UVM (Cakmak & Lopes 2012) on a world; one
  row per demonstration taught: the learner's wrong actions and alignment.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

__all__ = [
    "Experiment",
    "Parameter",
    "check_parameters",
    "experiments",
    "get_experiment",
    "register_experiment",
]


@dataclass(frozen=True)
class Parameter:
    """One parameter of an experiment.

    Attributes:
        default: Its value when a sweep does not set it; its type is the type expected
            (an int default also accepts nothing but ints; a float default accepts ints).
        choices: None, or a function returning the allowed values (called when checking).
        minimum: None, or the smallest allowed number.
        help: One line for documentation.
    """

    default: object
    choices: Callable[[], tuple] | None = None
    minimum: float | None = None
    help: str = ""


@dataclass(frozen=True)
class Experiment:
    """A registered experiment.

    Attributes:
        name: What ``sweep.experiment`` names.
        run: ``run(seed, **parameters) -> list[dict]`` rows with a ``step``.
        parameters: Name to :class:`Parameter`.
        description: One line.
        check: None, or ``check(parameters)`` that raises a ValueError starting with the
            parameter's name (``"acquisition: ..."``) for a combination it cannot run.
    """

    name: str
    run: Callable[..., list[dict]]
    parameters: dict
    description: str
    check: Callable[[dict], None] | None = None


_REGISTRY: dict[str, Experiment] = {}
RESERVED_COLUMNS = ("cell_id", "experiment", "setting", "seed", "step", "versions")
"""Columns every results file has; parameters and metrics may not use these names."""


def register_experiment(
    name: str,
    run: Callable[..., list[dict]],
    parameters: dict,
    description: str = "",
    *,
    check: Callable[[dict], None] | None = None,
) -> Experiment:
    """Register (or replace) an experiment under ``name``.

    Raises:
        TypeError: If ``run`` or ``check`` is not callable or ``parameters`` not a dict of
            :class:`Parameter`.
        ValueError: If ``name`` is empty.
    """
    if not isinstance(name, str) or not name:
        raise ValueError(f"name: expected a non-empty string, got {name!r}")
    if not callable(run):
        raise TypeError(f"run: expected a callable, got {type(run).__name__}")
    if not isinstance(parameters, dict) or not all(
        isinstance(p, Parameter) for p in parameters.values()
    ):
        raise TypeError("parameters: expected a dict of name to Parameter")
    if clash := sorted(set(parameters) & set(RESERVED_COLUMNS)):
        raise ValueError(f"parameters: {clash} are column names of every results file")
    if not isinstance(description, str):
        raise TypeError(f"description: expected a string, got {type(description).__name__}")
    if check is not None and not callable(check):
        raise TypeError(f"check: expected None or a callable, got {type(check).__name__}")
    _REGISTRY[name] = Experiment(name, run, dict(parameters), description, check)
    return _REGISTRY[name]


def experiments() -> dict[str, Experiment]:
    """Every registered experiment by name."""
    return dict(_REGISTRY)


def get_experiment(name: str) -> Experiment:
    """The experiment registered as ``name``; a ValueError lists the names otherwise."""
    if not isinstance(name, str):
        raise TypeError(f"name: expected a string, got {type(name).__name__}")
    if name not in _REGISTRY:
        raise ValueError(f"unknown experiment {name!r}; expected one of {', '.join(_REGISTRY)}")
    return _REGISTRY[name]


def _check_value(key: str, value, parameter: Parameter):
    default = parameter.default
    if isinstance(default, bool):
        ok = isinstance(value, bool)
    elif isinstance(default, int):
        ok = isinstance(value, int) and not isinstance(value, bool)
    elif isinstance(default, float):
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
        value = float(value) if ok else value
    else:
        ok = isinstance(value, type(default))
    if not ok:
        raise ValueError(f"{key}: expected {type(default).__name__}, got {value!r}")
    if parameter.minimum is not None and value < parameter.minimum:
        raise ValueError(f"{key}: expected at least {parameter.minimum:g}, got {value!r}")
    if parameter.choices is not None and value not in (allowed := parameter.choices()):
        raise ValueError(f"{key}: expected one of {', '.join(map(str, allowed))}, got {value!r}")
    return value


def check_parameters(name: str, parameters: dict, *, where: dict | None = None) -> dict:
    """An experiment's parameters with the defaults filled in, every value checked.

    Args:
        name: The registered experiment.
        parameters: The values set; keys must be parameters of the experiment.
        where: None, or each key's table in the sweep file (``"grid"``, ``"runs[2]"``),
            so that messages name the TOML key (``grid.method``).

    Raises:
        TypeError: If ``parameters`` is not a dict.
        ValueError: Naming the key: an unknown parameter, a value of the wrong type, out
            of range or not among the choices.
    """
    experiment = get_experiment(name)
    if not isinstance(parameters, dict):
        raise TypeError(f"parameters: expected a dict, got {type(parameters).__name__}")
    where = where or {}
    resolved = {key: p.default for key, p in experiment.parameters.items()}
    for key, value in parameters.items():
        label = f"{where[key]}.{key}" if key in where else key
        if key not in experiment.parameters:
            raise ValueError(
                f"{label}: {name} has no parameter {key!r}; expected one of "
                f"{', '.join(experiment.parameters)}"
            )
        resolved[key] = _check_value(label, value, experiment.parameters[key])
    if experiment.check is not None:
        try:
            experiment.check(resolved)
        except (TypeError, ValueError) as error:
            key, _, rest = str(error).partition(": ")
            if key in where:
                raise ValueError(f"{where[key]}.{key}: {rest}") from None
            raise ValueError(str(error)) from None
    return resolved


# --- irl ------------------------------------------------------------------------------------

IRL_METHODS = ("maxent", "mmp", "lp", "apprenticeship", "birl")
"""The estimators the ``irl`` experiment can fit."""
_BIRL = {"n_samples": 200, "burn_in": 100, "n_chains": 2, "thin": 1}


@functools.cache
def planted_worlds() -> tuple[str, ...]:
    """Registered worlds with a planted reward and no more than 10,000 states."""
    from rewardlearn.envs import registered

    worlds = []
    for spec in registered():
        mdp = _world(spec.id, 0)
        if mdp.true_weights is not None and mdp.n_states <= 10_000:
            worlds.append(spec.id)
    return tuple(worlds)


def _world(env: str, seed: int):
    from rewardlearn.envs import spec

    entry = spec(env)
    return entry.make(**({"rng": seed} if "rng" in entry.kwargs else {}))


def _estimator(method: str, seed: int):
    from rewardlearn import algorithms

    return {
        "maxent": algorithms.MaxEntIRL,
        "mmp": algorithms.MaxMarginPlanning,
        "lp": algorithms.LPIRL,
        "apprenticeship": lambda: algorithms.Apprenticeship(random_state=seed),
        "birl": lambda: algorithms.BayesianIRL(**_BIRL, random_state=seed),
    }[method]()


def _alignment(mdp, weights) -> float:
    """The cosine of learned and true weights; NaN for zero weights or tabular rewards."""
    from rewardlearn import metrics

    shaped = weights is not None and np.shape(weights) == mdp.true_weights.shape
    if not shaped or not np.any(weights):  # the cosine of zero weights is undefined
        return np.nan
    return float(metrics.alignment(weights, mdp.true_weights))


def _judged(mdp, policy, weights) -> dict:
    from rewardlearn import metrics

    truth = mdp.reward(mdp.true_weights)
    aligned = _alignment(mdp, weights)
    return {
        "nevd": float(metrics.nevd(mdp, policy, truth)),
        "evd": float(metrics.evd(mdp, policy, truth)),
        "policy_loss": float(metrics.policy_loss(mdp, policy, truth)),
        "alignment": aligned,
    }


def irl_rows(
    seed: int, *, env: str, method: str, demos: int, horizon: int, beta: float
) -> list[dict]:
    """Fit ``method`` on 1, 2, 4, ..., ``demos`` demonstrations of a Boltzmann expert.

    The world is drawn with ``seed`` (where it is random), the demonstrations with
    ``seed + 1``, the estimator with ``seed``; one row per number of demonstrations.
    """
    from rewardlearn.data import rollouts
    from rewardlearn.planning import softmax_policy, value_iteration

    mdp = _world(env, seed)
    truth = mdp.reward(mdp.true_weights)
    expert = softmax_policy(value_iteration(mdp, truth).Q, beta)
    trajectories = rollouts(mdp, expert, demos, mdp.horizon or horizon, rng=seed + 1)
    counts = sorted({min(2**k, demos) for k in range(demos.bit_length() + 1)})
    rows = []
    for count in counts:
        learner = _estimator(method, seed).fit(mdp, trajectories[:count])
        weights = getattr(learner, "weights_", None)
        rows.append({"step": count, **_judged(mdp, learner.policy_, weights)})
    return rows


register_experiment(
    "irl",
    irl_rows,
    {
        "env": Parameter("FeatureGrid-5x5-v0", planted_worlds, help="registered world"),
        "method": Parameter("maxent", lambda: IRL_METHODS, help="the estimator"),
        "demos": Parameter(8, minimum=1, help="most demonstrations"),
        "horizon": Parameter(15, minimum=1, help="steps per demonstration"),
        "beta": Parameter(10.0, minimum=0.0, help="expert rationality on Q*"),
    },
    "an IRL estimator on a planted-reward world: nEVD, EVD, policy loss, alignment",
)


# --- active ---------------------------------------------------------------------------------


def _active_worlds() -> tuple[str, ...]:
    from rewardlearn.active.experiment import environments

    return environments()


def _active_settings(parameters: dict):
    from rewardlearn.active.experiment import check_settings

    p = parameters
    return check_settings([p["acquisition"]], env=p["env"], query=p["query"],
                          queries=p["queries"], seeds=1, n_trajectories=p["n_trajectories"],
                          n_pairs=p["n_pairs"], n_samples=p["n_samples"])  # fmt: skip


def active_rows(
    seed: int,
    *,
    env: str,
    query: str,
    acquisition: str,
    queries: int,
    n_trajectories: int,
    n_pairs: int,
    n_samples: int,
) -> list[dict]:
    """One acquisition's alignment curve on one seed (``rewardlearn experiment active``).

    Exactly the rows :func:`rewardlearn.active.experiment.alignment_curves` makes for this
    seed, with ``step`` the number of answered queries; ``policy_loss`` is NaN on Driver,
    which has no tabular policy.
    """
    from rewardlearn.active.experiment import driver_run
    from rewardlearn.active.experiment_grid import grid_run

    _, settings = _active_settings(locals())
    options = {key: settings[key] for key in ("queries", "n_trajectories", "n_pairs", "n_samples")}
    if env == "driver":
        rows = driver_run(query, acquisition, seed, progress=None, **options)
    else:
        rows = grid_run(env, query, acquisition, seed, **options)
    return [{"step": row["queries"], "alignment": row["alignment"],
             "policy_loss": row.get("policy_loss", np.nan)} for row in rows]  # fmt: skip


register_experiment(
    "active",
    active_rows,
    {
        "env": Parameter("FeatureGrid-5x5-v0", _active_worlds, help="driver or a grid world"),
        "query": Parameter("comparison", lambda: ("comparison", "optimised", "state", "critique")),
        "acquisition": Parameter("mutual_information", help="acquisition function"),
        "queries": Parameter(10, minimum=1, help="answers per run"),
        "n_trajectories": Parameter(40, minimum=2, help="random trajectories per pool"),
        "n_pairs": Parameter(200, minimum=1, help="pairs drawn from them"),
        "n_samples": Parameter(200, minimum=1, help="posterior samples"),
    },
    "alignment (and policy loss on grids) against queries for an acquisition function",
    check=_active_settings,
)


# --- teaching -------------------------------------------------------------------------------


@functools.cache
def _teachable() -> tuple[str, ...]:
    worlds = []
    for env in planted_worlds():
        mdp = _world(env, 0)
        if mdp.horizon is None and mdp.n_states <= 1_000:
            worlds.append(env)
    return tuple(worlds)


def teaching_rows(seed: int, *, env: str, algo: str, learner: str, samples: int) -> list[dict]:
    """Teach a world's planted reward; one row per demonstration given, in the order chosen.

    Row ``step = k`` judges ``learner`` fitted on the first k demonstrations: its rate of
    wrong actions, its alignment and the state-action pairs shown so far.
    """
    from rewardlearn import metrics
    from rewardlearn.planning import value_iteration
    from rewardlearn.teaching import fit_learner, learned_weights, teach

    mdp = _world(env, seed)
    truth = mdp.reward(mdp.true_weights)
    options = {"n_samples": samples} if algo == "uvm" else {}
    result = teach(mdp, mdp.true_weights, algo=algo, learner=None, rng=seed, **options)
    rows = []
    for k in range(1, len(result.demonstrations) + 1):
        shown = result.demonstrations[:k]
        weights = learned_weights(fit_learner(mdp, shown, learner, rng=seed))
        policy = value_iteration(mdp, mdp.reward(weights)).policy
        rows.append({
            "step": k,
            "wrong_actions": float(metrics.fraction_wrong_actions(mdp, policy, truth)),
            "alignment": _alignment(mdp, weights),
            "pairs": int(sum(len(d) for d in shown)),
        })  # fmt: skip
    return rows


register_experiment(
    "teaching",
    teaching_rows,
    {
        "env": Parameter("FeatureGrid-5x5-v0", _teachable, help="discounted planted world"),
        "algo": Parameter("scot", lambda: ("scot", "uvm"), help="the teacher"),
        "learner": Parameter("mmp", lambda: ("mmp", "lp", "birl"), help="fitted on them"),
        "samples": Parameter(10_000, minimum=1, help="UVM's Monte Carlo samples"),
    },
    "machine teaching: the learner's wrong actions after each demonstration",
)
