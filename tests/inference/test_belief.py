import numpy as np
import pytest

import rewardlearn as rl
from rewardlearn.feedback import Comparison, Demonstration
from rewardlearn.humans import BoltzmannTeacher, PerfectTeacher
from rewardlearn.inference import GaussianPrior, SpherePrior, gaussian, mh, posterior, unit_sphere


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


# argument checks: every bad argument is a TypeError or ValueError that names it


@pytest.fixture(scope="module")
def small_answers():
    rng = np.random.default_rng(0)
    return BoltzmannTeacher([0.6, 0.8, 0.0], rng=1).answer(Comparison(rng.normal(size=(20, 2, 3))))


@pytest.fixture(scope="module")
def small_belief(small_answers):
    return posterior(small_answers, n_samples=40, burn_in=5, infer_beta=True, rng=0)


@pytest.mark.parametrize(
    ("setting", "error", "name"),
    [
        ({"target_acceptance": -5}, ValueError, "target_acceptance"),
        ({"target_acceptance": 1.0}, ValueError, "target_acceptance"),
        ({"target_acceptance": np.nan}, ValueError, "target_acceptance"),
        ({"target_acceptance": "0.3"}, TypeError, "target_acceptance"),
        ({"burn_in": "10"}, TypeError, "burn_in"),
        ({"burn_in": 1.5}, TypeError, "burn_in"),
        ({"burn_in": -1}, ValueError, "burn_in"),
        ({"burn_in": True}, TypeError, "burn_in"),
        ({"step_size": -0.1}, ValueError, "step_size"),
        ({"step_size": 0}, ValueError, "step_size"),
        ({"step_size": np.inf}, ValueError, "step_size"),
        ({"step_size": "0.3"}, TypeError, "step_size"),
        ({"n_samples": 0}, ValueError, "n_samples"),
        ({"n_samples": 10.0}, ValueError, "n_samples"),
        ({"n_chains": "4"}, ValueError, "n_chains"),
        ({"n_chains": -2}, ValueError, "n_chains"),
        ({"thin": 0}, ValueError, "thin"),
        ({"thin": 2.5}, ValueError, "thin"),
        ({"infer_beta": "no"}, TypeError, "infer_beta"),
        ({"infer_beta": 1}, TypeError, "infer_beta"),
        ({"log_beta_prior": (0.0,)}, ValueError, "log_beta_prior"),
        ({"log_beta_prior": 1.0}, ValueError, "log_beta_prior"),
        ({"log_beta_prior": (0.0, 0.0)}, ValueError, "log_beta_prior"),
        ({"log_beta_prior": (0.0, -1.0)}, ValueError, "log_beta_prior"),
        ({"log_beta_prior": (np.nan, 1.0)}, ValueError, "log_beta_prior"),
        ({"log_beta_prior": (0.0, np.inf)}, ValueError, "log_beta_prior"),
        ({"log_beta_prior": ("0", 1.0)}, TypeError, "log_beta_prior"),
        ({"log_beta_prior": (1e3, 1.0)}, ValueError, "log_beta_prior"),
        ({"rng": "seed"}, TypeError, "rng"),
    ],
)
def test_posterior_settings_are_checked(small_answers, setting, error, name):
    with pytest.raises(error, match=name):
        posterior(small_answers, infer_beta=setting.pop("infer_beta", True), **setting)


@pytest.mark.parametrize("prior", ["sphere", np.zeros(3), 3, SpherePrior, object()])
def test_something_that_is_not_a_prior_is_a_type_error(small_answers, prior):
    with pytest.raises(TypeError, match="prior"):
        posterior(small_answers, prior)


@pytest.mark.parametrize("feedback", ["small_answers", 3, np.zeros((2, 2, 3)), [None], {"a": 1}])
def test_something_that_is_not_feedback_is_a_type_error(small_answers, feedback):
    with pytest.raises(TypeError, match="feedback"):
        posterior(feedback)
    with pytest.raises(TypeError, match="feedback"):
        posterior([small_answers, feedback] if not isinstance(feedback, list) else feedback)


def test_zero_burn_in_and_generators_are_allowed(small_answers):
    belief = posterior((item for item in [small_answers]), burn_in=0, n_samples=8, rng=0)
    assert belief.samples.shape == (8, 3) and np.all(np.isfinite(belief.samples))
    numpy_scalars = posterior(
        small_answers, step_size=np.float32(0.25), burn_in=np.int64(3), n_samples=4
    )
    assert numpy_scalars.settings["burn_in"] == 3 and numpy_scalars.settings["step_size"] == 0.25


def test_belief_methods_check_their_arguments(small_belief, small_answers):
    for level in (0.0, 1.0, -0.5, 2.0, np.nan):
        with pytest.raises(ValueError, match="level"):
            small_belief.interval(level)
    with pytest.raises(TypeError, match="level"):
        small_belief.interval("0.9")
    low, high = small_belief.interval(0.5)
    assert np.all(low <= high) and low.shape == (3,)
    for burn_in, error in ((-5, ValueError), (1.5, TypeError), ("10", TypeError)):
        with pytest.raises(error, match="burn_in"):
            small_belief.update(small_answers, burn_in=burn_in)
    for more in ("small_answers", 3, [small_answers, None]):
        with pytest.raises(TypeError, match="more_feedback"):
            small_belief.update(more)
    with pytest.raises(ValueError, match="more_feedback"):
        small_belief.update(Comparison(np.zeros((1, 2, 4)), [0]))
    with pytest.raises(TypeError, match="rng"):
        small_belief.update(small_answers, rng="seed")
    assert small_belief.update([], burn_in=0, rng=0).betas.shape == (40, 1)
    assert small_belief.update(small_answers, burn_in=0, rng=0).betas.shape == (40, 2)


@pytest.mark.parametrize(
    ("make", "error", "name"),
    [
        (lambda: gaussian(3, 0), ValueError, "scale"),
        (lambda: gaussian(3, -1.0), ValueError, "scale"),
        (lambda: gaussian(3, np.inf), ValueError, "scale"),
        (lambda: gaussian(3, np.nan), ValueError, "scale"),
        (lambda: gaussian(3, "1"), TypeError, "scale"),
        (lambda: GaussianPrior(3, 0.0), ValueError, "scale"),
        (lambda: gaussian(0), ValueError, "d"),
        (lambda: gaussian(2.0), ValueError, "d"),
        (lambda: unit_sphere(0), ValueError, "d"),
        (lambda: unit_sphere("3"), ValueError, "d"),
        (lambda: SpherePrior(-1), ValueError, "d"),
        (lambda: unit_sphere(3).sample(np.random.default_rng(0), 0), ValueError, "n"),
        (lambda: gaussian(3).sample("rng", 2), TypeError, "rng"),
    ],
)
def test_priors_check_their_arguments(make, error, name):
    with pytest.raises(error, match=name):
        make()


def test_the_sampler_checks_its_arguments():
    state = mh.init(np.zeros((2, 1)), lambda X, aux: (np.zeros(len(X)), aux))
    info = mh.MHInfo(np.ones(2, bool), np.ones(2))
    for target in (-5, 0.0, 1.0, np.nan):
        with pytest.raises(ValueError, match="target"):
            mh.adapt_step_size(state, info, 0, target=target)
    with pytest.raises(TypeError, match="target"):
        mh.adapt_step_size(state, info, 0, target="0.3")
    with pytest.raises(ValueError, match="iteration"):
        mh.adapt_step_size(state, info, -1)
    with pytest.raises(TypeError, match="iteration"):
        mh.adapt_step_size(state, info, 1.5)
    for step_size, error in ((-1.0, ValueError), (np.inf, ValueError), ("0.1", TypeError)):
        with pytest.raises(error, match="step_size"):
            mh.init(np.zeros((2, 1)), lambda X, aux: (np.zeros(len(X)), aux), step_size=step_size)
    with pytest.raises(ValueError, match="position"):
        mh.init(np.full((2, 1), np.nan), lambda X, aux: (np.zeros(len(X)), aux))
    with pytest.raises(TypeError, match="log_density"):
        mh.init(np.zeros((2, 1)), "density")
