"""Every estimator of rewardlearn.algorithms keeps the estimator contract (check_estimator)."""

import gymnasium as gym
import numpy as np
import pytest

import rewardlearn as rl
from rewardlearn.algorithms import (
    AIRL,
    BIOIRL,
    CAIL,
    DREX,
    GAIL,
    ICGAIL,
    LPIRL,
    SSRR,
    TREX,
    Apprenticeship,
    BayesianIRL,
    BayesianREX,
    BehavioralCloning,
    DAgger,
    DeepMaxEntIRL,
    MaxEntIRL,
    MaxMarginPlanning,
    NeuralBehavioralCloning,
    PreferenceRL,
    SampleMaxEntIRL,
    TwoIWIL,
)
from rewardlearn.testing import check_estimator


def grid_world():
    mdp = rl.envs.feature_gridworld(4, 3, gamma=0.9, rng=0)
    expert = rl.planning.boltzmann_policy(mdp, mdp.reward(mdp.true_weights), beta=10)
    return mdp, expert, rl.data.rollouts(mdp, expert, 4, 8, rng=1)


def tabular(make):
    def case():
        mdp, _, demos = grid_world()
        return make(), lambda: (mdp, demos)

    return case


def dagger():
    mdp, expert, _ = grid_world()
    return DAgger(expert, n_iter=2, n_rollouts=2, horizon=6, random_state=0), lambda: (mdp,)


def cartpole(make, *extra):
    def case():
        env = gym.make("CartPole-v1")
        demos = rl.data.gym_rollouts(env, lambda o: int(o[2] + 0.5 * o[3] > 0), 2, rng=0)
        return make(), lambda: (env, demos, *extra)

    return case


def sample_maxent():
    mdp, _, demos = grid_world()
    env = rl.envs.TabularEnv(mdp, horizon=8)

    def features(states, actions):
        return mdp.features[states]

    return SampleMaxEntIRL(features, n_iter=2, random_state=0), lambda: (env, demos)


def preference_rl():
    estimator = PreferenceRL(
        n_labels=6,
        segment_length=5,
        ensemble_size=2,
        total_timesteps=64,
        n_rounds=2,
        n_envs=2,
        reward_steps=2,
        learner_kwargs={"n_steps": 16, "batch_size": 32, "n_epochs": 1},
        random_state=0,
    )
    return estimator, lambda: ("CartPole-v1",)


ADVERSARIAL = {
    "learner_kwargs": {"n_steps": 16, "batch_size": 32, "n_epochs": 1},
    "total_timesteps": 64,
    "n_envs": 2,
    "demo_batch_size": 16,
    "hidden": (8,),
    "random_state": 0,
}


SMALL_PPO = {"n_steps": 16, "batch_size": 32, "n_epochs": 1}
SNIPPETS = {"n_pairs": 8, "snippet_length": 5, "ensemble_size": 2, "reward_hidden": (8,),
            "reward_epochs": 2, "random_state": 0}  # fmt: skip


CASES = {
    BIOIRL: tabular(lambda: BIOIRL(n_samples=40, burn_in=10, random_state=0)),
    AIRL: cartpole(lambda: AIRL(potential_hidden=(8,), **ADVERSARIAL)),
    BayesianREX: tabular(lambda: BayesianREX(n_samples=40, burn_in=10, n_chains=2, random_state=0)),
    CAIL: cartpole(lambda: CAIL(**ADVERSARIAL), [(0, 1)]),
    DREX: cartpole(
        lambda: DREX(
            noise_schedule=(1.0, 0.5), n_rollouts=2, bc_hidden=(8,), bc_epochs=2, **SNIPPETS
        )
    ),
    ICGAIL: cartpole(lambda: ICGAIL(**ADVERSARIAL), {0: 1.0, 1: 0.0}),
    SSRR: cartpole(
        lambda: SSRR(
            airl_timesteps=64,
            airl_kwargs={
                "learner_kwargs": SMALL_PPO,
                "n_envs": 2,
                "demo_batch_size": 16,
                "hidden": (8,),
                "potential_hidden": (8,),
            },
            noise_schedule=(0.0, 0.3, 0.6, 1.0),
            n_rollouts=2,
            n_snippets=8,
            snippet_length=5,
            ensemble_size=1,
            reward_hidden=(8,),
            reward_epochs=1,
            random_state=0,
        )
    ),
    TREX: cartpole(
        lambda: TREX(total_timesteps=64, n_envs=2, learner_kwargs=SMALL_PPO, **SNIPPETS)
    ),
    TwoIWIL: cartpole(
        lambda: TwoIWIL(classifier_hidden=(8,), classifier_epochs=5, **ADVERSARIAL),
        {0: 1.0, 1: 0.0},
    ),
    Apprenticeship: tabular(lambda: Apprenticeship(max_iter=5, random_state=0)),
    BehavioralCloning: tabular(lambda: BehavioralCloning(smoothing=0.5)),
    BayesianIRL: tabular(lambda: BayesianIRL(n_samples=40, burn_in=10, random_state=0)),
    DAgger: dagger,
    DeepMaxEntIRL: tabular(lambda: DeepMaxEntIRL(hidden=(8,), max_iter=5, random_state=0)),
    GAIL: cartpole(lambda: GAIL(**ADVERSARIAL)),
    LPIRL: tabular(lambda: LPIRL()),
    MaxEntIRL: tabular(lambda: MaxEntIRL(max_iter=5)),
    MaxMarginPlanning: tabular(lambda: MaxMarginPlanning(max_iter=5)),
    NeuralBehavioralCloning: cartpole(
        lambda: NeuralBehavioralCloning(hidden=(8,), epochs=2, random_state=0)
    ),
    PreferenceRL: preference_rl,
    SampleMaxEntIRL: sample_maxent,
}


def test_every_estimator_has_a_case():
    estimators = {
        value for value in vars(rl.algorithms).values()
        if isinstance(value, type) and hasattr(value, "fit")
    }  # fmt: skip
    missing = estimators - set(CASES) - {rl.algorithms.MaxEntObjective}  # not an estimator
    assert not missing, f"no conformance case for {sorted(c.__name__ for c in missing)}"


@pytest.mark.parametrize("kind", list(CASES), ids=lambda kind: kind.__name__)
def test_estimators_keep_the_contract(kind):
    estimator, fit_arguments = CASES[kind]()
    check_estimator(estimator, fit_arguments)


class Mutating(MaxEntIRL):
    def __init__(self, *, max_iter=5):
        super().__init__(max_iter=max_iter * 2)


class NotSelf(MaxEntIRL):
    def fit(self, mdp, demonstrations):
        super().fit(mdp, demonstrations)
        return self.weights_


class Unseeded(BehavioralCloning):
    def fit(self, mdp, demonstrations):
        super().fit(mdp, demonstrations)
        self.noise_ = np.random.default_rng().random(3)
        return self


class Lax(BehavioralCloning):
    def fit(self, mdp, demonstrations):
        smoothing, self.smoothing = self.smoothing, 0.1 if isinstance(self.smoothing, str) else 1
        super().fit(mdp, demonstrations)
        self.smoothing = smoothing
        return self


@pytest.mark.parametrize(
    ("kind", "contract"),
    [(Mutating, "__init__ changes"), (NotSelf, "not self"), (Unseeded, "different values"),
     (Lax, "accepted the string")],
    ids=["init-changes-settings", "fit-not-self", "unseeded", "unchecked-setting"],
)  # fmt: skip
def test_planted_faults_are_caught(kind, contract):
    mdp, _, demos = grid_world()
    with pytest.raises(AssertionError, match=contract):
        check_estimator(kind(), lambda: (mdp, demos))
