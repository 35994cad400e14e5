import numpy as np
import pytest

import rewardlearn as rl
from rewardlearn.feedback import Comparison, Demonstration
from rewardlearn.humans import BoltzmannTeacher, PerfectTeacher
from rewardlearn.inference import gaussian, posterior, unit_sphere


def planted_comparisons(seed, model, n=200, d=4):
    """Random pairs whose feature differences are standard normal, answered with beta 1."""
    rng = np.random.default_rng(seed)
    w = rng.normal(size=d)
    w /= np.linalg.norm(w)
    first = rng.normal(size=(n, d))
    second = first - rng.normal(size=(n, d))
    query = Comparison(np.stack([first, second], axis=1), model=model)
    return w, BoltzmannTeacher(w, beta=1.0, rng=seed).answer(query)


@pytest.mark.parametrize("model", ["bradley_terry", "thurstone"])
def test_posterior_mean_aligns_with_planted_weights(model):
    alignments = []
    for seed in range(5):
        w, answers = planted_comparisons(seed, model)
        belief = posterior(answers, unit_sphere(4), rng=seed)
        alignments.append(rl.metrics.alignment(belief.mean(), w))
        assert belief.samples.shape == (2000, 4)
        assert 0.15 < belief.acceptance_rate < 0.6
        diagnostics = belief.diagnostics()
        assert np.all(diagnostics["rhat"] < 1.1) and np.all(diagnostics["ess"] > 50)
    assert np.mean(alignments) >= 0.9


def test_one_dimensional_posterior_matches_quadrature():
    rng = np.random.default_rng(0)
    features = rng.normal(size=(30, 2, 1))
    answers = BoltzmannTeacher([0.8], beta=1.0, rng=1).answer(Comparison(features))
    grid = np.linspace(-6, 6, 6001)
    log_density = answers.log_likelihood(grid[:, None]) - 0.5 * grid**2
    density = np.exp(log_density - log_density.max())
    cdf = np.cumsum(density) / density.sum()
    belief = posterior(answers, gaussian(1), n_samples=20000, n_chains=8, thin=2, rng=2)
    sampled = np.sort(belief.samples[:, 0])
    empirical = np.arange(1, len(sampled) + 1) / len(sampled)
    assert np.max(np.abs(empirical - np.interp(sampled, grid, cdf))) < 0.03
    assert belief.mean()[0] == pytest.approx(np.sum(grid * density) / density.sum(), abs=0.03)


def test_update_continues_the_chains_with_more_feedback():
    w, answers = planted_comparisons(3, "bradley_terry", n=20)
    _, more = planted_comparisons(3, "bradley_terry", n=400)
    more = Comparison(more.options, BoltzmannTeacher(w, rng=4).answer(more).chosen)
    early = posterior(answers, rng=0)
    later = early.update(more, rng=1)
    assert len(later.feedback) == 2
    assert rl.metrics.alignment(later.mean(), w) > rl.metrics.alignment(early.mean(), w)
    # the posterior spread shrinks as answers accumulate
    assert later.samples.std(axis=0).sum() < early.samples.std(axis=0).sum()


def test_mixed_feedback_and_dimension_checks():
    mdp = rl.envs.feature_gridworld(4, 3, gamma=0.9, rng=0)
    reward = mdp.reward(mdp.true_weights)
    demos = rl.data.rollouts(mdp, rl.planning.boltzmann_policy(mdp, reward, beta=10), 3, 10, rng=0)
    trajectories = rl.data.rollouts(mdp, np.full((16, 5), 0.2), 20, 10, rng=1)
    features = rl.data.trajectory_features(mdp, trajectories).reshape(10, 2, 3)
    comparisons = BoltzmannTeacher(mdp.true_weights, rng=0).answer(Comparison(features))
    belief = posterior([Demonstration(mdp, demos, beta=5.0), comparisons], n_samples=400, rng=0)
    assert belief.samples.shape == (400, 3)
    # one-hot colours and equal-length trajectories: only differences between weights count
    centred = belief.mean() - belief.mean().mean()
    truth = mdp.true_weights - mdp.true_weights.mean()
    assert rl.metrics.alignment(centred, truth) > 0.8
    with pytest.raises(ValueError, match="disagree on the number of features"):
        posterior([comparisons, Comparison(np.zeros((1, 2, 5)), [0])])
    with pytest.raises(ValueError, match="prior: expected dimension 3"):
        posterior(comparisons, unit_sphere(4))
    with pytest.raises(ValueError, match="at least one feedback item"):
        posterior([])


def test_teachers():
    rng = np.random.default_rng(0)
    options = rng.normal(size=(1, 3, 2)).repeat(20_000, axis=0)
    w = np.array([1.0, -0.5])
    answers = BoltzmannTeacher(w, beta=2.0, rng=0).answer(rl.feedback.Choice(options))
    expected = np.exp(rl.feedback.Choice(options[:1], beta=2.0).choice_log_probabilities(w)[0, 0])
    np.testing.assert_allclose(
        np.bincount(answers.chosen, minlength=3) / 20_000, expected, atol=0.01
    )
    best = PerfectTeacher(w).answer(rl.feedback.Choice(options[:5]))
    np.testing.assert_array_equal(best.chosen, np.argmax(options[:5] @ w, axis=1))
    with pytest.raises(TypeError, match="expected a choice-type feedback query"):
        PerfectTeacher(w).answer("which one?")


def test_diagnostics_flag_chains_that_disagree():
    _, answers = planted_comparisons(0, "bradley_terry")
    belief = posterior(answers, n_samples=400, burn_in=0, step_size=1e-4, rng=0)
    # four chains that barely moved from four random starts
    assert np.max(belief.diagnostics()["rhat"]) > 1.5


def test_rationality_of_each_source_can_be_inferred():
    rng = np.random.default_rng(0)
    w = rng.normal(size=3)
    w /= np.linalg.norm(w)
    careful = BoltzmannTeacher(w, beta=5.0, rng=1).answer(Comparison(rng.normal(size=(300, 2, 3))))
    noisy = BoltzmannTeacher(w, beta=0.5, rng=2).answer(Comparison(rng.normal(size=(300, 2, 3))))
    belief = posterior([careful, noisy], infer_beta=True, n_samples=4000, rng=0)
    assert belief.betas.shape == (4000, 2)
    np.testing.assert_allclose(np.median(belief.betas, axis=0), [5.0, 0.5], rtol=0.25)
    assert rl.metrics.alignment(belief.mean(), w) > 0.95
    more = BoltzmannTeacher(w, beta=2.0, rng=3).answer(Comparison(rng.normal(size=(100, 2, 3))))
    assert belief.update(more, rng=1).betas.shape == (4000, 3)
    assert posterior(careful, n_samples=10, burn_in=1, rng=0).betas is None


def test_teachers_rank_by_plackett_luce():
    rng = np.random.default_rng(5)
    options = rng.normal(size=(3, 2))
    w = np.array([1.0, 0.5])
    best = PerfectTeacher(w).answer(rl.feedback.Ranking(np.stack([options] * 4)))
    np.testing.assert_array_equal(best.chosen, np.tile(np.argsort(-(options @ w)), (4, 1)))
    many = BoltzmannTeacher(w, beta=1.0, rng=0).answer(
        rl.feedback.Ranking(np.stack([options] * 30_000))
    )
    counts = {}
    for order in map(tuple, many.chosen):
        counts[order] = counts.get(order, 0) + 1
    exact = rl.feedback.Ranking(options[None]).choice_log_probabilities(w)[0, 0]
    orders = list(__import__("itertools").permutations(range(3)))
    observed = np.array([counts.get(o, 0) for o in orders]) / 30_000
    np.testing.assert_allclose(observed, np.exp(exact), atol=0.01)


def test_a_wide_gaussian_prior_is_explored_in_its_own_units():
    flat = Comparison(np.array([[[0.0, 0.0, 0.0], [1e-6, 0.0, 0.0]]]), [0])
    belief = posterior(flat, gaussian(3, 1000.0), n_samples=8000, burn_in=1000, rng=1)
    np.testing.assert_allclose(belief.samples.std(axis=0), 1000.0, rtol=0.2)
