"""
Teach a robot with SCOT
=======================

Most of this library is about a robot learning from whatever a person happens to show it.
Machine teaching turns the question around: a teacher who knows the reward chooses the
demonstrations, and wants the fewest that leave the learner no room for a wrong policy.
Set Cover Optimal Teaching (SCOT; Brown & Niekum, AAAI 2019) does it in three steps:

1. describe every reward under which the teacher's optimal policy is optimal, its
   *behavioural equivalence class* (BEC), by a set of half-spaces;
2. note which half-spaces each candidate demonstration implies;
3. cover all the half-spaces with as few demonstrations as possible, greedily.

This tutorial computes the BEC of a grid world's optimal policy with
:func:`rewardlearn.teaching.bec`, picks SCOT's demonstrations with
:func:`rewardlearn.teaching.scot`, and compares them with the same number (and twice the
number) of demonstrations chosen at random, by how well Bayesian IRL learns from each.
"""

# %%
# A world to teach
# ----------------
#
# A 7x7 grid with 6 colours and a planted unit-norm weight vector :math:`w^*`
# (``rl.envs.feature_gridworld(7, 6, gamma=0.9, rng=0)``); every cell is a start state.
# The teacher's policy :math:`\pi^*` is optimal for :math:`R(s) = w^{*\top}\phi(s)`.

import time

import matplotlib.pyplot as plt
import numpy as np

import rewardlearn as rl
from rewardlearn.plotting import plot_values

mdp = rl.envs.feature_gridworld(7, 6, gamma=0.9, rng=0)
w_star = mdp.true_weights
true_reward = mdp.reward(w_star)
print("weights:", np.round(w_star, 2))

# %%
# The behavioural equivalence class
# ---------------------------------
#
# Write :math:`\mu^{\pi}(s, a) \in \mathbb{R}^d` for the discounted feature expectations
# of taking :math:`a` in :math:`s` and following :math:`\pi` afterwards, so that
# :math:`Q^{\pi}_w(s, a) = w^\top \mu^{\pi}(s, a)`. By Ng & Russell's Theorem 1 (ICML
# 2000), :math:`\pi^*` is optimal for exactly the weights in
#
# .. math::
#
#    \mathrm{BEC}(\pi^*) = \{ w : w^\top (\mu^{\pi^*}(s, a) - \mu^{\pi^*}(s, b)) \ge 0
#       \ \text{for every } s, \text{ every optimal } a \text{ and every } b \},
#
# an intersection of half-spaces through the origin. Most of them are redundant.
# ``bec(mdp, weights)`` scales the normals to unit length, drops zero rows (actions with
# the same feature expectations) and duplicates, and removes every constraint implied by
# the others with a linear program each (HiGHS); what is left are the facets of the
# cone. It returns a :class:`~rewardlearn.teaching.BEC`: ``constraints`` ``(m, d)``, the
# ``states``, ``actions`` and ``alternatives`` that first gave each one, ``implied_by``
# ``(S, A, m)`` (which state-action pairs imply which constraint) and the
# ``behaviour`` (the optimal policy with its ``mu`` ``(S, A, d)``). An optimal policy
# with ties between actions that lead to different features has no unique BEC and is
# refused unless ``allow_ties=True``.

classes = rl.teaching.bec(mdp, w_star)
S, A, m = classes.implied_by.shape
print(f"{m} non-redundant constraints in {mdp.n_features} dimensions")
for normal, s, a, b in zip(
    classes.constraints, classes.states, classes.actions, classes.alternatives, strict=True
):
    print(
        f"state {s:2d}: action {rl.envs.ACTION_NAMES[a]:>5} over {rl.envs.ACTION_NAMES[b]:>5}"
        f"  normal {np.round(normal, 2)}"
    )
print("true weights inside:", bool(np.all(classes.constraints @ w_star >= -1e-9)))

# %%
# SCOT's demonstrations
# ---------------------
#
# A demonstration :math:`D` of :math:`\pi^*` shows some pairs :math:`(s, a)`; by the
# paper's Corollary 1 it implies the half-spaces of those pairs only,
# :math:`\mathrm{BEC}(D \mid \pi^*)`. SCOT offers one rollout of :math:`\pi^*` from every
# start state (each stops at a terminal state or before it would revisit a state) and
# repeatedly adds the one that covers the most constraints not yet covered, until
# :math:`\mathrm{BEC}(D \mid \pi^*) = \mathrm{BEC}(\pi^*)`. Set cover is submodular, so the
# greedy choice is within a factor :math:`\ln m` of the fewest demonstrations. Each
# chosen rollout is then cut where it reaches a state an earlier one showed
# (``merge=True``): a learner that makes every shown action optimal then has
# :math:`\pi^*` optimal too.
#
# ``scot(mdp, weights, learner=None)`` only teaches; ``learner="birl"`` (the default),
# ``"mmp"``, ``"lp"`` or any estimator would also fit a learner on the result. Other
# settings: ``horizon`` (the longest rollout), ``length_one`` (also offer single pairs),
# ``budget`` (at most this many demonstrations) and ``rng``. It returns a
# :class:`~rewardlearn.teaching.TeachingResult` with ``demonstrations``, ``covered``
# ``(m,)``, ``bec``, ``n_pairs`` and the learner's ``weights``.

start = time.perf_counter()
taught = rl.teaching.scot(mdp, w_star, learner=None, rng=0)
print(
    f"SCOT: {len(taught.demonstrations)} demonstrations, {taught.n_pairs} pairs, "
    f"{int(taught.covered.sum())}/{m} constraints covered, "
    f"{time.perf_counter() - start:.2f} s"
)

fig, ax = plt.subplots(figsize=(6.4, 5.2), layout="constrained")
plot_values(
    mdp,
    true_reward,
    ax=ax,
    cmap="Greys_r",
    title="True reward (light: high) and SCOT's demonstrations",
)
cols = mdp.grid_shape[1]
for i, demo in enumerate(taught.demonstrations):
    r, c = np.divmod(demo.states, cols)
    colour = plt.cm.tab10(i)
    ax.plot(c, r, "-o", color=colour, linewidth=3, markersize=5)
    ax.plot(c[0], r[0], "s", color=colour, markersize=11, label=f"demonstration {i + 1}")
for s in np.unique(classes.states):
    r, c = divmod(int(s), cols)
    ax.plot(c, r, "*", color="gold", markersize=13, markeredgecolor="black")
ax.plot(
    [],
    [],
    "*",
    color="gold",
    markeredgecolor="black",
    markersize=11,
    label="state of a BEC constraint",
)
ax.legend(fontsize=7, ncol=3, loc="upper center", bbox_to_anchor=(0.5, -0.02))
plt.show()

# %%
# Each demonstration starts at its square. A star marks, for each constraint, the first
# state found whose optimal action implies it (``classes.states``); other state-action
# pairs often imply the same constraint (``implied_by``), so a demonstration can cover it
# without passing through the star.
#
# How fast the constraints are covered
# ------------------------------------
#
# The candidates are the rollouts of :math:`\pi^*` from every start state
# (:func:`rewardlearn.teaching.candidate_demonstrations`). A random teacher shows them in
# random order; ``implied_by`` says which constraints each one covers. SCOT covers all of
# them with its first few; random orders need many more.

candidates = rl.teaching.candidate_demonstrations(mdp, classes.behaviour, rng=0)


def covered(demonstrations):
    """Fraction of BEC(pi*) that the demonstrations imply (Corollary 1)."""
    pairs = [classes.implied_by[d.states, d.actions].any(axis=0) for d in demonstrations]
    return float(np.any(pairs, axis=0).mean()) if pairs else 0.0


rng = np.random.default_rng(0)
orders = [rng.permutation(len(candidates)) for _ in range(20)]
shown = np.arange(0, 16)
random_cover = np.array(
    [[covered([candidates[i] for i in order[:n]]) for n in shown] for order in orders]
)
scot_cover = [covered(taught.demonstrations[:n]) for n in shown]

fig, ax = plt.subplots(figsize=(6.4, 3.6), layout="constrained")
ax.plot(shown, scot_cover, "o-", label="SCOT")
ax.plot(shown, random_cover.mean(axis=0), "s--", label="random rollouts (mean of 20)")
ax.fill_between(
    shown,
    *np.percentile(random_cover, [10, 90], axis=0),
    alpha=0.2,
    label="random, 10th-90th percentile",
)
ax.set_xlabel("demonstrations shown")
ax.set_ylabel("fraction of BEC constraints covered")
ax.set_title(f"Covering the {m} constraints of BEC(pi*)")
ax.legend(fontsize=8)
plt.show()

# %%
# What a learner makes of them
# ----------------------------
#
# The learner is Bayesian IRL (Ramachandran & Amir, IJCAI 2007) with a near-optimal
# demonstrator model (:math:`\beta = 1000`), read at its MAP sample
# (:func:`rewardlearn.teaching.learned_weights`), as in the paper. Its reward is judged by
# the share of states where its optimal policy takes an action that is wrong under the
# true reward (:func:`rewardlearn.metrics.fraction_wrong_actions`). SCOT's
# demonstrations are compared with random sets of candidates of the same size and of
# twice the size, six draws each. The chains are shorter than
# :data:`rewardlearn.teaching.scot.BIRL_SETTINGS` (1,600 samples over 8 chains) to keep
# the tutorial quick.


def wrong_actions(demonstrations, seed):
    """% of states where BIRL's MAP reward from ``demonstrations`` acts wrongly."""
    learner = rl.algorithms.BayesianIRL(beta=1000.0, n_samples=400, burn_in=200, random_state=seed)
    learner = rl.teaching.fit_learner(mdp, demonstrations, learner)
    weights = rl.teaching.learned_weights(learner)
    policy = rl.planning.value_iteration(mdp, mdp.reward(weights)).policy
    return 100 * rl.metrics.fraction_wrong_actions(mdp, policy, true_reward)


start = time.perf_counter()
k = len(taught.demonstrations)
results = {"SCOT": ([wrong_actions(taught.demonstrations, 0)], [taught.n_pairs])}
for label, size in ((f"random, {k}", k), (f"random, {2 * k}", 2 * k)):
    wrong, pairs = [], []
    for seed in range(6):
        pick = rng.choice(len(candidates), size=size, replace=False)
        demos = [candidates[i] for i in pick]
        wrong.append(wrong_actions(demos, seed))
        pairs.append(sum(len(d) for d in demos))
    results[label] = (wrong, pairs)
for label, (wrong, pairs) in results.items():
    print(f"{label:>10}: {np.mean(wrong):5.1f}% wrong actions, {np.mean(pairs):4.1f} pairs")
print(f"learners fitted in {time.perf_counter() - start:.1f} s")

fig, ax = plt.subplots(figsize=(6.4, 3.6), layout="constrained")
for x, (wrong, pairs) in enumerate(results.values()):
    ax.bar(x, np.mean(wrong), color="tab:blue" if x == 0 else "tab:grey", alpha=0.6)
    ax.scatter(np.full(len(wrong), x), wrong, color="black", zorder=3, s=14)
    ax.text(
        x, max(np.max(wrong), 0.5) + 0.5, f"{np.mean(pairs):.0f} pairs", ha="center", fontsize=8
    )
ax.set_xticks(
    range(len(results)),
    [
        f"{label}\ndemonstrations" if label != "SCOT" else f"SCOT\n{k} demonstrations"
        for label in results
    ],
)
ax.set_ylabel("wrong actions of BIRL's policy (%)")
ax.set_ylim(0, 1.15 * max(max(w) for w, _ in results.values()) + 1)
ax.set_title("Learning from SCOT's demonstrations and from random ones")
plt.show()

# %%
# With every constraint covered, the learner's reward must lie in
# :math:`\mathrm{BEC}(\pi^*)`, so its policy is the teacher's; random demonstrations of
# the same size usually leave a constraint uncovered and the learner free to pick a
# reward that acts wrongly somewhere, and even twice as many do not always cover the
# class. In this run BIRL made no wrong action from SCOT's 16 pairs,
# 14.3% on average from five random demonstrations (11.7 pairs) and 9.2% from ten (25
# pairs). On the benchmark's 9x9 worlds with 8 features (``python
# benchmarks/teaching.py``, 10 worlds, the full BIRL learner), SCOT's whole rollouts take
# 10.8 demonstrations and 35.6 pairs with no wrong action, in 0.07 s per world;
# :func:`rewardlearn.teaching.uvm`, the uncertainty-volume baseline of Cakmak & Lopes
# (AAAI 2012), picks fewer demonstrations and leaves 2.5% of actions wrong.
# ``rewardlearn teach --env FeatureGrid-8x8-v0 --algo scot`` runs SCOT on the command line
# and draws the demonstrations.
