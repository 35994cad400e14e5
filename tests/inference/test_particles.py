import numpy as np
import pytest

import rewardlearn as rl
from rewardlearn.feedback import Comparison, Critique, Demonstration, WeakComparison
from rewardlearn.humans import BoltzmannTeacher
from rewardlearn.inference import particle_belief, pool_feedback, posterior, systematic_resample


def answered_pairs(n, d=4, seed=0, beta=1.0):
    rng = np.random.default_rng(seed)
    truth = rng.normal(size=d)
    truth /= np.linalg.norm(truth)
    teacher = BoltzmannTeacher(truth, beta=beta, rng=seed + 1)
    queries = rng.normal(size=(n, 1, 2, d))
    return truth, [teacher.answer(WeakComparison(q, tie=0.5, beta=beta)) for q in queries]


def test_one_answer_at_a_time_matches_the_mcmc_posterior():
    _, items = answered_pairs(40)
    belief = particle_belief(4, n_particles=2000, rng=0)
    for k, item in enumerate(items):
        belief = belief.update(item, rng=np.random.default_rng([1, k]))
    # the 40 answers pooled into one item: the same likelihood and, step for step, the same
    # chain as the 40 items (the samples are equal), in a twentieth of the time
    reference = posterior(pool_feedback(items), n_samples=8000, rng=0)
    np.testing.assert_allclose(belief.mean(), reference.mean(), atol=0.03)
    low, high = belief.interval(0.9)
    ref_low, ref_high = np.quantile(reference.samples, [0.05, 0.95], axis=0)
    np.testing.assert_allclose(low, ref_low, atol=0.06)
    np.testing.assert_allclose(high, ref_high, atol=0.06)
    assert 0.1 < belief.acceptance_rate < 0.9
    np.testing.assert_allclose(np.linalg.norm(belief.samples, axis=1), 1.0)  # on the sphere


def test_the_belief_concentrates_on_planted_weights():
    truth, items = answered_pairs(150, beta=3.0, seed=3)
    belief = particle_belief(4, n_particles=500, rng=0).update(items[:75], rng=1)
    belief = belief.update(items[75:], rng=2)
    assert float(belief.mean() @ truth / np.linalg.norm(belief.mean())) > 0.97
    assert len(belief.feedback) == 150


def test_updates_are_reproducible_from_the_seed():
    _, items = answered_pairs(5)
    first = particle_belief(4, n_particles=100, rng=3)
    again = particle_belief(4, n_particles=100, rng=3)
    for k, item in enumerate(items):
        first = first.update(item, rng=np.random.default_rng([9, k]))
        again = again.update(item, rng=np.random.default_rng([9, k]))
    np.testing.assert_array_equal(first.samples, again.samples)


def test_systematic_resampling_keeps_proportions():
    log_weights = np.log(np.array([0.5, 0.25, 0.125, 0.125]))
    picked = systematic_resample(np.random.default_rng(0), np.repeat(log_weights, 1))
    assert picked.shape == (4,)
    counts = np.bincount(systematic_resample(np.random.default_rng(0), np.log(
        np.repeat([0.5, 0.25, 0.125, 0.125], 250) / 250)) // 250, minlength=4)  # fmt: skip
    np.testing.assert_array_equal(counts, [500, 250, 125, 125])  # exact, not just on average


def test_pooling_keeps_the_likelihood():
    from rewardlearn.data import rollouts
    from rewardlearn.envs import make

    _, items = answered_pairs(6)
    mdp = make("FeatureGrid-5x5-v0")
    demos = rollouts(mdp, np.full((25, 5), 0.2), 3, horizon=4, rng=0)
    items += [Demonstration(mdp, [t], beta=2.0) for t in demos]
    items += [Critique(mdp, [1, 2], [0, 3], [True, False]), Critique(mdp, [4], [1], [False])]
    items += [Comparison(np.ones((1, 2, 4)), [0], model="thurstone")]
    pooled = pool_feedback(items)
    assert len(pooled) == 4  # comparisons, demonstrations, critiques, the Thurstone pair
    W = np.random.default_rng(0).normal(size=(7, 4))
    np.testing.assert_allclose(
        sum(item.log_likelihood(W) for item in pooled),
        sum(item.log_likelihood(W) for item in items),
        rtol=1e-10,
    )


@pytest.mark.parametrize(
    ("call", "name"),
    [(lambda: rl.inference.particle_belief(3, moves=1.5), "moves"),
     (lambda: rl.inference.particle_belief(3, moves=-1), "moves"),
     (lambda: rl.inference.particle_belief(3, step_size=np.inf), "step_size"),
     (lambda: rl.inference.particle_belief(3, step_size="0.3"), "step_size"),
     (lambda: rl.inference.particle_belief(3, n_particles=10.0), "n_particles"),
     (lambda: rl.inference.particle_belief(prior="x"), "prior"),
     (lambda: rl.inference.particle_belief(4, prior=rl.inference.unit_sphere(3)), "prior"),
     (lambda: rl.inference.particle_belief(3, rng=0).update("x"), "more_feedback"),
     (lambda: rl.inference.particle_belief(3, rng=0).update([None]), "more_feedback"),
     (lambda: rl.inference.particle_belief(3, rng=0).interval("0.9"), "level"),
     (lambda: rl.inference.particle_belief(3, rng=0).interval(1.0), "level"),
     (lambda: rl.inference.ParticleBelief(np.zeros((0, 3)), (), None), "samples"),
     (lambda: rl.inference.pool_feedback("abc"), "feedback"),
     (lambda: rl.inference.systematic_resample(np.random.default_rng(0), []), "log_weights"),
     (lambda: rl.inference.systematic_resample(np.random.default_rng(0), [np.nan]),
      "log_weights"),
     (lambda: rl.inference.systematic_resample(np.random.default_rng(0), [-np.inf] * 3),
      "log_weights")],
)  # fmt: skip
def test_particle_belief_arguments_are_checked(call, name):
    with pytest.raises((ValueError, TypeError), match=name):
        call()
