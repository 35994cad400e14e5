"""Fuzz specs of rl.language: the sentence encoder, the text task and the text reward model.

The encoder and a fitted model are built once per process, on first use (the test module
builds them before any timed call: loading the encoder takes seconds).
"""

from __future__ import annotations

import functools

import numpy as np
from hypothesis import strategies as st
from strategies import (
    ITER,
    OMIT,
    Arg,
    Opaque,
    array_kind,
    bad,
    float_kind,
    index_kind,
    int_kind,
    rng_kind,
    spec,
)

LAYER = "language"
TEXTS = ("a b", "c d", "e f", "g h")
RANKINGS = [["a b", "c d", "e f"], ["c d", "a b"]]
RUNES = "ᚠᛇᚻ᛫ᛒᛦᚦ"  # every word piece is unknown to the tokenizer
RNG = Arg("rng", 0, rng_kind())


@functools.cache
def encoder():
    """The packaged sentence encoder, loaded once, with the shared texts encoded."""
    from rewardlearn.language import SentenceEncoder

    made = SentenceEncoder()
    made.encode([*TEXTS, *(t for r in RANKINGS for t in r)])
    return made


@functools.cache
def fitted():
    """A two-head model fitted to the shared rankings."""
    from rewardlearn.language import TextRewardModel

    return TextRewardModel(encoder(), n_heads=2, epochs=3, random_state=0).fit(RANKINGS)


@functools.cache
def task():
    from rewardlearn.language import make_text_task

    return make_text_task(2, rng=0)


def _texts(names=(), empty_ok=True):
    """Bad sequences of sentences, and short drawn texts (which may work or be refused)."""
    invalid = [None, "a b", b"a b", 3, Opaque(), {"a": 1}, [None], [1.0], [b"a"], [Opaque()]]
    invalid += [[""], ["   "], ["x" * 1001], [RUNES], ["\ud800"], ["a b", "\udfff c"], [["a"]]]
    edge = [("a b", "c d"), ["a b", "a b"], [" x "], ["\x00a"], np.array(["a b"]), ["😀"]]
    pools = [bad(invalid + ([] if empty_ok else [[]]), edge + ([[]] if empty_ok else []), names)]
    drawn = st.lists(st.text(max_size=6), min_size=0 if empty_ok else 1, max_size=3)
    return st.one_of(*pools, drawn.map(lambda v: (v, False, tuple(names))))


def _rankings(w, v, encoded=True):
    """Bad rankings; one the tokenizer cannot read is only refused where it is encoded."""
    invalid = [None, [], "a b", 3, Opaque(), [None], ["a b"], [["a b"]], [["a b", "a b"]]]
    invalid += [[["a b", ""]], [["a b", 3]], [["\ud800", "a b"]], [[]]]
    invalid += [[["a b", "x" * 1001]], [("a b", b"c")], [{"a b", "c d"}]]
    edge = [[("a b", "c d")], (("a b", "c d", "e f", "g h"),), [["a b", "c d"]] * 3]
    (invalid if encoded else edge).append([[RUNES, "a b"]])
    drawn = st.lists(st.text(max_size=5), min_size=2, max_size=3).map(lambda r: ([r], False, ()))
    return st.one_of(bad(invalid, edge), drawn)


def _encoder(w, v):
    return bad(["abc", 3, Opaque(), {}, b"x", [], True], [])


def _device(w, v):
    invalid = ["nope", "", "gpu", 3, None, Opaque(), b"cpu", ["cpu"], "cuda:99", "cpu:x"]
    return bad(invalid, ["cpu:0"])


def _finite_rewards(model):
    values = model.reward(list(TEXTS))
    return None if np.all(np.isfinite(values)) else f"non-finite rewards {values}"


def _fit(encoder_, hidden, n_heads, epochs, lr, weight_decay, random_state, rankings):
    from rewardlearn.language import TextRewardModel

    model = TextRewardModel(encoder_, hidden=hidden, n_heads=n_heads, epochs=epochs, lr=lr,
                            weight_decay=weight_decay, random_state=random_state)  # fmt: skip
    return model.fit(rankings)


def _samples(w):
    return np.random.default_rng(4).normal(size=(3, 4))


def _groups(w, v):
    invalid = [[[0, 60]], [[0, 0]], [[0]], [0, 1], [[0.0, 1.0]], [[True, False]], "a", None]
    invalid += [[[-1, 0]], np.zeros((2, 0), int), [[0, [1]]], Opaque(), [[0, 2**64]]]
    return bad(invalid, [np.zeros((0, 2), int), np.array([[5, 0]], np.uint8)], ("groups",))


def _text(w, v):
    invalid = [3, None, b"a b", "", "123 !!", ["a"], Opaque()]
    return bad(invalid, ["a", "\ud800 a", "Please thank you", "x" * 5000])


def _check_ranking_result(result):
    return None if isinstance(result, list) else f"returned {type(result).__name__}"


spec(LAYER, "language.SentenceEncoder",
     [Arg("batch_size", OMIT, int_kind(1)), Arg("device", OMIT, _device)],
     lambda **kw: __import__("rewardlearn").language.SentenceEncoder(**kw),
     examples=20, requires=("language.SentenceEncoder",))  # fmt: skip

spec(LAYER, "language.SentenceEncoder.encode",
     [Arg("sentences", list(TEXTS[:2]), _texts(("sentences",)))],
     lambda **kw: encoder().encode(**kw), examples=60,
     requires=("language.SentenceEncoder",))  # fmt: skip

spec(LAYER, "language.TextRewardModel.fit",
     [Arg("encoder_", lambda w: encoder(), _encoder, aliases=("encoder",)),
      Arg("hidden", 0, int_kind(0, high=4096)), Arg("n_heads", 2, int_kind(1, high=256)),
      Arg("epochs", 3, ITER), Arg("lr", 0.05, float_kind(0.0, low_open=True)),
      Arg("weight_decay", 1e-5, float_kind(0.0)), Arg("random_state", 0, rng_kind()),
      Arg("rankings", RANKINGS, _rankings)],
     _fit, examples=60, check=_finite_rewards, requires=("language.TextRewardModel",))  # fmt: skip

spec(LAYER, "language.TextRewardModel.reward",
     [Arg("responses", list(TEXTS), _texts(("responses",)))],
     lambda **kw: fitted().reward(**kw), examples=30,
     requires=("language.TextRewardModel",))  # fmt: skip

spec(LAYER, "language.TextRewardModel.reward_samples",
     [Arg("responses", list(TEXTS[1:]), _texts(("responses",)))],
     lambda **kw: fitted().reward_samples(**kw), examples=25,
     requires=("language.TextRewardModel",))  # fmt: skip

spec(LAYER, "language.TextRewardModel.best_of_n",
     [Arg("prompt_responses", list(TEXTS[:3]), _texts(("prompt_responses",), empty_ok=False)),
      Arg("n", OMIT, int_kind(1, nullable=True, high=3))],
     lambda **kw: fitted().best_of_n(**kw), examples=40,
     requires=("language.TextRewardModel",))  # fmt: skip

spec(LAYER, "language.check_rankings",
     [Arg("rankings", RANKINGS, lambda w, v: _rankings(w, v, encoded=False))],
     lambda **kw: __import__("rewardlearn").language.check_rankings(**kw), examples=20,
     check=_check_ranking_result, requires=("language.check_rankings",))  # fmt: skip

spec(LAYER, "language.select_to_rank",
     [Arg("samples", _samples, lambda w, v: array_kind(v)), Arg("K", 3, int_kind(2, high=4)),
      RNG],
     lambda samples, K, rng: __import__("rewardlearn").language.select_to_rank(samples, K, rng=rng),
     examples=30, requires=("language.select_to_rank",))  # fmt: skip

spec(LAYER, "language.disagreement", [Arg("samples", _samples, lambda w, v: array_kind(v))],
     lambda **kw: __import__("rewardlearn").language.disagreement(**kw), examples=25,
     requires=("language.disagreement",))  # fmt: skip

spec(LAYER, "language.make_text_task",
     [Arg("n_per_prompt", 2, int_kind(2, high=150)), RNG],
     lambda n_per_prompt, rng: __import__("rewardlearn").language.make_text_task(
         n_per_prompt, rng=rng), examples=15, requires=("language.make_text_task",))  # fmt: skip

spec(LAYER, "language.rank_responses",
     [Arg("reward", lambda w: np.linspace(-1, 1, 6), lambda w, v: array_kind(v)),
      Arg("groups", [[0, 1, 2], [3, 4, 5]], _groups),
      Arg("beta", OMIT, float_kind(0.0, low_open=True, inf_ok=True)), RNG],
     lambda rng, **kw: __import__("rewardlearn").language.rank_responses(**kw, rng=rng),
     examples=30, requires=("language.rank_responses",))  # fmt: skip

spec(LAYER, "language.text_attributes", [Arg("text", "Thanks, a b", _text)],
     lambda **kw: __import__("rewardlearn").language.text_attributes(**kw), examples=15,
     requires=("language.text_attributes",))  # fmt: skip

spec(LAYER, "language.TextTask.responses_to", [Arg("prompt", 1, lambda w, v: index_kind(4))],
     lambda **kw: task().responses_to(**kw), examples=20,
     requires=("language.make_text_task",))  # fmt: skip


def _field(name):
    return lambda w: getattr(task(), name)


def _text_tuple(w, v, extra_ok=False):
    """Bad texts; one more prompt than ``prompt_of`` uses is fine, one more response is not."""
    invalid = [None, list(v), (1, 2), "abc", (*v[:-1], v[0]) if len(v) > 1 else (3,)]
    extra = [(*v, "extra")]
    return st.one_of(bad(invalid, extra if extra_ok else []),
                     bad([v[:-1], *([] if extra_ok else extra)], [], names=("*",)))  # fmt: skip


def _prompt_of(w, v):
    invalid = [None, "a", v + 0.5, v + 10, -v - 1, v.astype(str), Opaque()]
    return st.one_of(bad(invalid, [v.tolist(), v.astype(np.uint8)]),
                     bad([v[:-1], v[..., None]], [], names=("*",)))  # fmt: skip


def _make_task(**fields):
    from rewardlearn.language import TextTask

    return TextTask(**fields)


spec(LAYER, "language.TextTask",
     [Arg("prompts", _field("prompts"), lambda w, v: _text_tuple(w, v, extra_ok=True)),
      Arg("responses", _field("responses"), _text_tuple),
      Arg("prompt_of", _field("prompt_of"), _prompt_of),
      *(Arg(f, _field(f), lambda w, v: array_kind(v)) for f in ("attributes", "features")),
      Arg("reward", _field("reward"), lambda w, v: array_kind(v))],
     _make_task, examples=40, requires=("language.TextTask",))  # fmt: skip


def _ranking_pairs(**kw):
    from rewardlearn.language.text_reward import ranking_pairs

    return ranking_pairs(**kw)


spec(LAYER, "language.text_reward.ranking_pairs", [Arg("K", 4, int_kind(0, huge=False))],
     _ranking_pairs, examples=20, requires=("language.TextRewardModel",))  # fmt: skip


# comparative language feedback
DIFFERENCES = np.array([[0.1, -2.0, 0.5, 0.0], [3.0, 1.0, 0.0, -1.0]])


def _lang():
    return __import__("rewardlearn").language


@functools.cache
def grounding():
    """The shipped Driver grounding on the shared encoder, its vocabulary encoded."""
    made = _lang().driver_grounding(encoder())
    made.vocabulary_directions()
    return made


@functools.cache
def space():
    """A latent space fitted in one epoch on a few Driver pairs."""
    _, steps, _ = _lang().driver_trajectories(8, rng=0)
    pairs = np.array([[0, 1], [2, 3], [4, 5], [6, 7]])
    fitted = _lang().LatentSpace(latent_dim=3, hidden=4, epochs=1, encoder=encoder(),
                                 random_state=0)  # fmt: skip
    return fitted.fit(steps, pairs, list(TEXTS))


def _pairs_features(w):
    return np.random.default_rng(5).normal(size=(2, 2, 4))


def _sentences2(names):
    return lambda w, v: _texts(names, empty_ok=False)


spec(LAYER, "language.describe_differences",
     [Arg("differences", DIFFERENCES, lambda w, v: array_kind(v)),
      Arg("scale", OMIT, lambda w, v: array_kind(np.ones(4), nullable=True))],
     lambda **kw: _lang().describe_differences(**kw), examples=30,
     requires=("language.describe_differences",))  # fmt: skip

spec(LAYER, "language.LanguageTask.sentences",
     [Arg("meanings", np.array([[0, 1], [3, -1]]), lambda w, v: array_kind(v)), RNG,
      Arg("split", OMIT, lambda w, v: bad(["test", None, 3], ["hard"]))],
     lambda **kw: _lang().DRIVER_LANGUAGE.sentences(**kw), examples=30,
     requires=("language.DRIVER_LANGUAGE",))  # fmt: skip

spec(LAYER, "language.language_pairs",
     [Arg("features", lambda w: np.random.default_rng(1).normal(size=(6, 4)),
          lambda w, v: array_kind(v)),
      Arg("n_pairs", 5, int_kind(1, high=10**6, huge=False)), RNG,
      Arg("split", OMIT, lambda w, v: bad(["test", None], ["heldout"]))],
     lambda features, n_pairs, rng, **kw: _lang().language_pairs(
         features, _lang().DRIVER_LANGUAGE, n_pairs, rng, **kw),
     examples=30, requires=("language.language_pairs",))  # fmt: skip

spec(LAYER, "language.driver_step_inputs",
     [Arg("states", lambda w: np.zeros((2, 51, 4)), lambda w, v: array_kind(v))],
     lambda **kw: _lang().driver_step_inputs(**kw), examples=20,
     requires=("language.driver_step_inputs",))  # fmt: skip

spec(LAYER, "language.improve",
     [Arg("latents", lambda w: np.eye(3), lambda w, v: array_kind(v)),
      Arg("current", 0, lambda w, v: index_kind(3)),
      Arg("sentence_latent", lambda w: np.array([0.0, 1.0, 0.0]), lambda w, v: array_kind(v)),
      Arg("candidates", OMIT, int_kind(1, nullable=True))],
     lambda **kw: _lang().improve(**kw), examples=30, requires=("language.improve",))  # fmt: skip

spec(LAYER, "language.SentenceGrounding.comparisons",
     [Arg("pairs", _pairs_features, lambda w, v: array_kind(v)),
      Arg("sentences", ["Drive faster.", "Stay in your lane."], _sentences2(("sentences",))),
      Arg("beta", OMIT, float_kind(0.0, low_open=True))],
     lambda **kw: grounding().comparisons(**kw), examples=40,
     requires=("language.SentenceGrounding",))  # fmt: skip

spec(LAYER, "language.SentenceGrounding.scores",
     [Arg("pairs", _pairs_features, lambda w, v: array_kind(v)),
      Arg("sentences", ["Drive faster.", "Stay in your lane."], _sentences2(("sentences",)))],
     lambda **kw: grounding().scores(**kw), examples=30,
     requires=("language.SentenceGrounding",))  # fmt: skip

spec(LAYER, "language.SentenceGrounding",
     [Arg("weights", lambda w: np.zeros((384, 2)) + 0.01, lambda w, v: array_kind(v)),
      Arg("bias", lambda w: np.array([0.1, -0.1]), lambda w, v: array_kind(v)),
      Arg("feature_names", ("a", "b"), lambda w, v: bad([("a",), (1, 2), None], [["a", "b"]])),
      Arg("vocabulary", ["Go.", "Stop."], _sentences2(("vocabulary",)))],
     lambda **kw: _lang().SentenceGrounding(**kw), examples=30,
     requires=("language.SentenceGrounding",))  # fmt: skip

spec(LAYER, "language.LatentSpace.scores",
     [Arg("latents", lambda w: np.random.default_rng(2).normal(size=(4, 3)),
          lambda w, v: array_kind(v)),
      Arg("pairs", lambda w: np.array([[0, 1], [3, 2]]), _groups),
      Arg("sentences", list(TEXTS[:2]), _sentences2(("sentences",)))],
     lambda **kw: space().scores(**kw), examples=30,
     requires=("language.LatentSpace",))  # fmt: skip


def _mask(w, v):
    return bad([None, np.ones(3, bool), v.astype(int), "all"], [~v])


spec(LAYER, "language.pairwise_accuracy",
     [Arg("rankings", np.array([[0, 1, 2], [3, 2, 1]]), lambda w, v: array_kind(v)),
      Arg("score", lambda w: np.linspace(1.0, 0.0, 6), lambda w, v: array_kind(v))],
     lambda **kw: _lang().pairwise_accuracy(**kw), examples=30,
     requires=("language.pairwise_accuracy",))  # fmt: skip

spec(LAYER, "language.split_responses", [RNG],
     lambda **kw: _lang().split_responses(task(), **kw), examples=15,
     requires=("language.split_responses",))  # fmt: skip

spec(LAYER, "language.ranking_queries",
     [Arg("mask", lambda w: np.ones(len(task().responses), bool), _mask),
      Arg("m", 3, int_kind(1, high=10**5, huge=False)), RNG,
      Arg("size", 2, int_kind(1, high=2))],
     lambda **kw: _lang().ranking_queries(task(), **kw), examples=30,
     requires=("language.ranking_queries",))  # fmt: skip

spec(LAYER, "language.ranking_texts",
     [Arg("rows", np.array([[0, 1], [2, 3]]), lambda w, v: array_kind(v))],
     lambda **kw: _lang().ranking_texts(task(), **kw), examples=20,
     requires=("language.ranking_texts",))  # fmt: skip
