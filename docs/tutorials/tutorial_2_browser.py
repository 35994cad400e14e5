"""
Ask a person 20 questions in the browser
========================================

Comparisons are among the easiest feedback to give: a person watches two drives of a robot car
and says which they prefer. Each answer is a noisy vote on the reward weights, and active
learning picks the next pair so that the answer is expected to tell the most about them
(Sadigh et al., RSS 2017; Biyik et al., CoRL 2019, mutual information). rewardlearn runs
these sessions in a web page: the person answers with the mouse or keyboard, every answer
is stored in a session file before the page acknowledges it, and the page shows the
current estimate of the weights.

With a person, start the server (the ``cli`` and ``web`` extras: ``pip install -e
".[cli,web]"``) and open http://127.0.0.1:8000/ in a browser:

.. code-block:: bash

   rewardlearn serve --env driver --query comparison --acquisition mutual_information

then press *Start*, answer 20 questions (A better, B better, about equal, or skip), and
press *Download your answers*. Other options are ``--queries`` (20 by default),
``--beta`` (the person's rationality, as the learner models it), ``--db`` (the session
store, ``rewardlearn-sessions.db`` by default) and ``--port``.

A documentation build has no person at the keyboard, so this tutorial runs the same
application in-process and lets a simulated person answer: a Boltzmann-rational teacher
with hidden weights. It drives the app's session manager, the object behind every route
the page calls.
"""

# %%
# The app without a server
# ------------------------
#
# :func:`rewardlearn.web.create_app` builds the FastAPI application that ``rewardlearn
# serve`` runs, over a session store (here an SQLite file in a temporary folder) and the
# default settings of new sessions (:data:`rewardlearn.humans.DEFAULT_SETTINGS`: ``env``
# ``"driver"``, ``query`` ``"comparison"``, ``acquisition`` ``"mutual_information"``,
# ``queries`` 20, 400 particles, ...); the ``seed`` setting fixes the session's particles
# and random choices, which are otherwise drawn per session. Every route of the app is a
# thin wrapper of one method of its :class:`rewardlearn.humans.SessionManager`,
# ``app.state.manager``, which this tutorial calls directly; the route each call stands
# for is named beside it. (With ``httpx``, which the ``dev`` extra installs, FastAPI's
# ``TestClient(app)`` sends the same requests to the app in-process.)
#
# The Driver domain's pool holds 40 random drives, so a session chooses among their 780
# pairs. Each drive is summarised by four features (lane keeping, speed, heading and
# collision, each averaged over the drive and normalised), and a person is modelled as
# preferring drive A over B with probability
#
# .. math::
#
#    P(A \succ B \mid w) = \frac{\exp(\beta\, w^\top \Phi_A)}
#       {\exp(\beta\, w^\top \Phi_A) + \exp(\beta\, w^\top \Phi_B)
#        + \nu \sqrt{\exp(\beta\, w^\top \Phi_A) \exp(\beta\, w^\top \Phi_B)}},
#
# Bradley-Terry with Davidson's (1970) "about equal" as a third answer, whose propensity is
# the setting ``tie`` :math:`\nu` (0.5 by default); the feedback item is
# :class:`rewardlearn.feedback.WeakComparison`. Here the learner assumes
# :math:`\beta = 4`, which is also the simulated person's rationality.

import tempfile
import time
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import rewardlearn as rl

folder = tempfile.TemporaryDirectory()
store = Path(folder.name) / "sessions.db"
app = rl.web.create_app(
    store,
    {
        "env": "driver",
        "query": "comparison",
        "acquisition": "mutual_information",
        "queries": 20,
        "beta": 4.0,
        "seed": 0,
    },
)
manager = app.state.manager  # a rewardlearn.humans.SessionManager
print({key: manager.defaults[key] for key in ("env", "query", "acquisition", "queries")})

# %%
# Start a session
# ---------------
#
# The *Start* button sends ``POST /api/sessions``, which calls ``manager.create()`` and
# returns the session's token (the only key to it) and its page, ``/s/<token>``.
# ``GET /api/sessions/<token>`` returns ``manager.state(token)``, what the page shows:
# progress, the estimate (posterior mean and 95% credible interval of each weight) and
# the pending query.

token = manager.create()
state = manager.state(token)
print("features:", state["features"])
print(
    "question",
    state["query"]["id"],
    "of",
    state["total"],
    "- options shown:",
    len(state["query"]["options"]),
)
print("estimate before any answer:", np.round(state["estimate"]["mean"], 3))

# %%
# A simulated person answers 20 queries
# -------------------------------------
#
# :class:`rewardlearn.humans.BoltzmannTeacher` holds the person's hidden unit-norm weights
# and answers a query drawn from the model above. It reads the features of the two drives
# from the stored query record (``manager.store.query(token, id)``); a person reads the
# animation instead. Its answer, 0 (A), 1 (B) or 2 (about equal), is given as the page
# sends it, ``{"choice": 0 | 1 | "equal"}``, to ``manager.answer(token, query_id,
# answer)`` (the route ``POST /api/sessions/<token>/answers``). The answer is committed
# to the store, the belief is updated, and the reply is the new state with the next
# query.
#
# The belief is 400 particles, drawn from the uniform prior on the unit sphere; after each
# answer they are resampled by its likelihood and moved by 8 Metropolis-Hastings steps
# (the settings ``particles`` and ``moves``). The next pair is the one of highest mutual
# information between the answer :math:`c` and the weights,
#
# .. math::
#
#    I(c; w) = H(\bar P) - \mathbb{E}_w\, H(P_w), \qquad
#    \bar P = \mathbb{E}_w\, P_w,
#
# scored over 200 of the particles (``scoring_samples``) with
# :func:`rewardlearn.active.mutual_information`: a pair whose answer the particles disagree
# on, though each of them is confident.

rng = np.random.default_rng(4)
truth = rng.normal(size=4)
truth /= np.linalg.norm(truth)
person = rl.humans.BoltzmannTeacher(truth, beta=4.0, rng=5)

estimates = [state["estimate"]]
start = time.perf_counter()
while not state["done"]:
    query_id = state["query"]["id"]
    record = manager.store.query(token, query_id)
    features = np.asarray(record["features"])  # (2, 4): the two drives shown
    pair = rl.feedback.WeakComparison(features[None], tie=0.5)
    answer = int(person.answer(pair).chosen[0])
    state = manager.answer(token, query_id, {"choice": "equal" if answer == 2 else answer})
    estimates.append(state["estimate"])
seconds = time.perf_counter() - start
print(f"{state['answered']} answers in {seconds:.1f} s ({1000 * seconds / 20:.0f} ms each)")

samples = manager.belief(token).samples
alignment = float(np.mean(samples @ truth / np.linalg.norm(samples, axis=1)))
print("true weights:      ", np.round(truth, 3))
print("posterior mean:    ", np.round(state["estimate"]["mean"], 3))
print(f"expected alignment: {alignment:.3f}")

# %%
# The estimate after each answer
# ------------------------------
#
# The page shows these numbers after every answer; here they are plotted over the
# session. Each panel is one weight: the posterior mean and its 95% credible interval
# after 0, 1, ..., 20 answers, with the person's true weight dashed. In this run the
# heading weight was pinned down after about ten answers while the collision weight kept
# the widest interval, and the expected alignment
# :math:`\mathbb{E}[w^\top w^* / \lVert w \rVert]` of the particles with the true
# weights reached 0.98 after 20 answers.

mean = np.array([e["mean"] for e in estimates])  # (21, 4)
low = np.array([e["low"] for e in estimates])
high = np.array([e["high"] for e in estimates])
answered = np.arange(len(estimates))

fig, axes = plt.subplots(2, 2, figsize=(7.5, 5), sharex=True, sharey=True, layout="constrained")
for j, ax in enumerate(axes.flat):
    ax.fill_between(answered, low[:, j], high[:, j], alpha=0.3, label="95% interval")
    ax.plot(answered, mean[:, j], label="posterior mean")
    ax.axhline(truth[j], color="black", linestyle="--", label="true weight")
    ax.set_title(state["features"][j])
for ax in axes[1]:
    ax.set_xlabel("answers")
for ax in axes[:, 0]:
    ax.set_ylabel("weight")
axes[0, 0].legend(fontsize=7, loc="lower right")
fig.suptitle("A simulated person's 20 comparisons of Driver trajectories")
plt.show()

# %%
# Download the answers and read them back
# ---------------------------------------
#
# *Download your answers* fetches ``GET /api/sessions/<token>/feedback.jsonl``, a file
# named ``feedback-`` and the token's first 8 characters, whose text is ``manager.export(token)``:
# the session as a feedback dataset of :mod:`rewardlearn.feedback` (JSON lines: a header
# with metadata, then the answers; skips and undone answers are left out). Without a
# server, ``rewardlearn export --session <token> --out answers.jsonl`` writes the same
# file. :func:`rewardlearn.feedback.load_feedback` reads it back as feedback items, and
# :func:`rewardlearn.feedback.feedback_metadata` its header.

path = Path(folder.name) / "feedback.jsonl"
path.write_text(manager.export(token), encoding="utf-8")
items = rl.feedback.load_feedback(path)
print(rl.feedback.feedback_metadata(path))
print(
    len(items),
    "items of type",
    type(items[0]).__name__,
    "- first answer:",
    items[0].chosen,
    "beta",
    items[0].beta,
)

# %%
# The file is all that is needed to learn again, offline: here
# :func:`rewardlearn.inference.posterior` samples the posterior of the weights from the
# 20 answers by MCMC (on the command line, ``rewardlearn learn --feedback feedback.jsonl``
# does the same and also reports R-hat and effective sample sizes). Its mean agrees with
# the session's particle estimate up to Monte Carlo error.

belief = rl.inference.posterior(items, n_samples=1000, burn_in=300, rng=0)
offline_low, offline_high = belief.interval(0.95)
fig, ax = plt.subplots(figsize=(6.4, 3.4), layout="constrained")
x = np.arange(len(truth))
ax.errorbar(
    x - 0.1,
    mean[-1],
    yerr=[mean[-1] - low[-1], high[-1] - mean[-1]],
    fmt="o",
    capsize=3,
    label="session (particles)",
)
ax.errorbar(
    x + 0.1,
    belief.mean(),
    fmt="s",
    capsize=3,
    yerr=[belief.mean() - offline_low, offline_high - belief.mean()],
    label="from the downloaded file (MCMC)",
)
ax.plot(x, truth, "k_", markersize=20, label="true weight")
ax.set_xticks(x, state["features"])
ax.set_ylabel("weight")
ax.set_title("Posterior after 20 answers, live and from the file")
ax.legend(fontsize=8)
plt.show()

folder.cleanup()

# %%
# Without the web extra
# ---------------------
#
# The manager needs no web app at all, and any front end can drive it:
# ``rl.humans.SessionManager(path, settings)``, then ``create()`` for a token,
# ``state(token)``, ``answer(token, query_id, answer)``, ``undo(token, query_id)`` and
# ``export(token)``. ``rewardlearn ask --env driver --query comparison`` asks the same
# questions in a terminal, and ``rewardlearn serve --study study.toml`` runs a study with
# an experimenter's page (see the README's *Run a study*).
