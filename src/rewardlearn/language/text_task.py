"""A synthetic text task with a known hidden reward, and simulated people who rank responses.

Responses to a few prompts are assembled from templates (nothing is downloaded): an optional
polite opening, two to five explanatory sentences each in a plain or a technical wording, and
an optional polite closing. Every response is scored from its text alone by a weighted sum of
measurable attributes (see :func:`text_attributes`), standardised over the task's responses:

==================  ============================================  ============
attribute           measured as                                   true weight
==================  ============================================  ============
``length``          words / 10                                    +0.3
``reading_level``   mean letters per word                         -0.5
``politeness``      politeness markers ("please", "thank", ...)   +1.0
``jargon``          jargon words ("latency", "heuristic", ...)    -1.0
==================  ============================================  ============

so the person prefers polite, plain ("make it less technical"), somewhat longer answers.
Rankers are Boltzmann-rational over the hidden reward: a K-wise ranking is drawn from the
Plackett-Luce model with rationality ``beta`` (Luce 1959; Plackett 1975), the same teacher
noise the reward models of InstructGPT (Ouyang et al. 2022) are trained under.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from rewardlearn._validation import as_float_array, as_rng

__all__ = [
    "ATTRIBUTES",
    "JARGON",
    "POLITENESS",
    "TRUE_WEIGHTS",
    "TextTask",
    "make_text_task",
    "rank_responses",
    "text_attributes",
]

ATTRIBUTES = ("length", "reading_level", "politeness", "jargon")
"""The text attributes the hidden reward of the text task weighs, in order."""
TRUE_WEIGHTS = np.array([0.3, -0.5, 1.0, -1.0])
"""Hidden weights of the standardised attributes, in the order of :data:`ATTRIBUTES`."""

POLITENESS = ("please", "thank", "happy to help", "hope this helps", "glad", "kindly")
JARGON = (
    "latency", "throughput", "heuristic", "parameterised", "asynchronous", "stochastic",
    "orthogonal", "idempotent", "amortised", "deterministic", "bandwidth", "protocol",
    "algorithm", "optimisation", "convergence", "architecture", "instantiate", "kernel",
)  # fmt: skip

_OPENINGS = ("Thanks for asking!", "Happy to help.", "Glad you asked, thank you.", "Sure.")
_CLOSINGS = ("I hope this helps.", "Please ask if anything is unclear.", "Thanks again.")
_PROMPTS = {
    "How do I make my website load faster?": (
        ("Make your pictures smaller before you put them online.",
         "Apply lossy compression heuristics to reduce asset bandwidth and latency."),
        ("Keep fewer things on the first page.",
         "Minimise the critical rendering path and defer asynchronous resources."),
        ("Use a service that keeps copies of your site near your visitors.",
         "Deploy a content delivery architecture to improve throughput and latency."),
        ("Save pages people often see so they do not need to load again.",
         "Instantiate deterministic caching protocol layers for idempotent requests."),
        ("Remove add-ons you do not use.", "Prune parameterised plugin dependencies."),
    ),
    "How can I sleep better?": (
        ("Go to bed at the same time each night.",
         "Maintain a deterministic circadian schedule to optimise sleep architecture."),
        ("Keep your room dark and cool.",
         "Regulate ambient luminance and thermal parameters for convergence to sleep."),
        ("Put your phone away an hour before bed.",
         "Reduce blue-light bandwidth exposure, an orthogonal stochastic disruptor."),
        ("Avoid coffee late in the day.",
         "Limit adenosine antagonist intake, whose latency spans many hours."),
        ("Take a short walk during the day.", "Apply a heuristic aerobic optimisation protocol."),
    ),
    "What should I cook for dinner tonight?": (
        ("A simple pasta with tomatoes and garlic is quick.",
         "A pasta algorithm with amortised preparation latency is optimal."),
        ("Try a stir fry with whatever vegetables you have.",
         "Instantiate a stochastic vegetable kernel in a high-throughput wok protocol."),
        ("Soup is easy and warms you up.",
         "Soup offers deterministic thermal convergence with low procedural overhead."),
        ("Eggs on toast take five minutes.",
         "An egg-based architecture minimises preparation latency and bandwidth."),
        ("Make a big salad with some beans.",
         "Orthogonal legume and leaf parameters yield an idempotent salad."),
    ),
    "How do I start learning to code?": (
        ("Pick one language and write small programs every day.",
         "Select a language runtime and iterate on deterministic algorithm kernels."),
        ("Follow a free beginner course.",
         "Consume a parameterised curriculum with asynchronous feedback protocol."),
        ("Build a tiny project you care about.",
         "Instantiate an end-to-end architecture to drive convergence of skills."),
        ("Ask for help when you get stuck.",
         "Leverage community bandwidth when heuristic debugging fails to converge."),
        ("Read other people's code.", "Analyse orthogonal codebases for throughput patterns."),
    ),
}  # fmt: skip
PROMPTS = tuple(_PROMPTS)

_WORD = re.compile(r"[A-Za-z']+")


def text_attributes(text: str) -> np.ndarray:
    """Raw attributes of one response, in the order of :data:`ATTRIBUTES`.

    Args:
        text: A response.

    Returns:
        ``(4,)``: words / 10, mean letters per word, politeness markers, jargon words.
    """
    if not isinstance(text, str):
        raise TypeError(f"text: expected a string, got {type(text).__name__}")
    words = [w.lower() for w in _WORD.findall(text)]
    if not words:
        raise ValueError("text: a response needs at least one word")
    lowered = text.lower()
    politeness = sum(len(re.findall(rf"\b{re.escape(m)}", lowered)) for m in POLITENESS)
    jargon = sum(len(re.findall(rf"\b{re.escape(j)}", lowered)) for j in JARGON)
    mean_letters = float(np.mean([len(w) for w in words]))
    return np.array([len(words) / 10.0, mean_letters, politeness, jargon], dtype=float)


@dataclass(frozen=True)
class TextTask:
    """Responses to prompts with their hidden reward.

    Attributes:
        prompts: ``(P,)`` prompt texts.
        responses: ``(n,)`` response texts (all distinct).
        prompt_of: ``(n,)`` index of each response's prompt.
        attributes: ``(n, 4)`` raw attributes (:func:`text_attributes`).
        features: ``(n, 4)`` attributes standardised over the task's responses.
        reward: ``(n,)`` hidden reward ``features @ TRUE_WEIGHTS``.
    """

    prompts: tuple[str, ...]
    responses: tuple[str, ...]
    prompt_of: np.ndarray
    attributes: np.ndarray
    features: np.ndarray
    reward: np.ndarray

    def __post_init__(self) -> None:
        for name in ("prompts", "responses"):
            texts = getattr(self, name)
            if not isinstance(texts, tuple) or not all(isinstance(t, str) for t in texts):
                raise TypeError(f"{name}: expected a tuple of strings, got {texts!r:.60}")
            if len(set(texts)) != len(texts):
                raise ValueError(f"{name}: expected distinct texts")
        n, P = len(self.responses), len(self.prompts)
        prompt_of = np.asarray(self.prompt_of)
        if prompt_of.dtype.kind not in "iu" or prompt_of.shape != (n,):
            raise ValueError(f"prompt_of: expected ({n},) integer prompt indices")
        if n and (prompt_of.min() < 0 or prompt_of.max() >= P):
            raise ValueError(f"prompt_of: expected indices 0 to {P - 1}")
        object.__setattr__(self, "prompt_of", prompt_of)
        for name, shape in (("attributes", (n, 4)), ("features", (n, 4)), ("reward", (n,))):
            value = as_float_array(getattr(self, name), name)
            if value.shape != shape:
                raise ValueError(f"{name}: expected shape {shape}, got {value.shape}")
            object.__setattr__(self, name, value)

    def responses_to(self, prompt: int) -> np.ndarray:
        """Indices of the responses to prompt ``prompt`` (0 to P - 1)."""
        is_int = isinstance(prompt, (int, np.integer)) and not isinstance(prompt, (bool, np.bool_))
        if not is_int or not 0 <= prompt < len(self.prompts):
            raise ValueError(
                f"prompt: expected an index 0 to {len(self.prompts) - 1}, got {prompt!r}"
            )
        return np.flatnonzero(self.prompt_of == prompt)


def _response(rng: np.random.Generator, points, technical: float) -> str:
    n = int(rng.integers(2, len(points) + 1))
    chosen = rng.choice(len(points), size=n, replace=False)
    parts = [] if rng.random() < 0.5 else [str(rng.choice(_OPENINGS))]
    parts += [points[i][int(rng.random() < technical)] for i in sorted(chosen)]
    if rng.random() < 0.5:
        parts.append(str(rng.choice(_CLOSINGS)))
    return " ".join(parts)


def make_text_task(n_per_prompt: int = 40, *, rng=None) -> TextTask:
    """Generate the task: ``n_per_prompt`` distinct responses to each of the four prompts.

    Each response draws its own share of technical wording (uniform on [0, 1]), so the pool
    ranges from plain to heavily technical.

    Args:
        n_per_prompt: Responses per prompt (at most 150).
        rng: Seed or ``np.random.Generator``.

    Returns:
        A :class:`TextTask` of ``4 * n_per_prompt`` responses.
    """
    if isinstance(n_per_prompt, bool) or not isinstance(n_per_prompt, (int, np.integer)):
        raise TypeError(f"n_per_prompt: expected an integer, got {n_per_prompt!r}")
    if not 2 <= n_per_prompt <= 150:
        raise ValueError(f"n_per_prompt: expected 2 to 150, got {n_per_prompt}")
    rng = as_rng(rng)
    responses, prompt_of = [], []
    for p, points in enumerate(_PROMPTS.values()):
        seen: set[str] = set()
        while len(seen) < n_per_prompt:
            text = _response(rng, points, technical=float(rng.random()))
            if text not in seen:
                seen.add(text)
                responses.append(text)
                prompt_of.append(p)
    attributes = np.stack([text_attributes(r) for r in responses])
    spread = attributes.std(axis=0)
    features = (attributes - attributes.mean(axis=0)) / np.where(spread > 0, spread, 1.0)
    return TextTask(
        prompts=PROMPTS,
        responses=tuple(responses),
        prompt_of=np.asarray(prompt_of),
        attributes=attributes,
        features=features,
        reward=features @ TRUE_WEIGHTS,
    )


def rank_responses(reward, groups, beta: float = 2.0, *, rng=None) -> np.ndarray:
    """Boltzmann-rational K-wise rankings: Plackett-Luce draws over the hidden reward.

    The best response is drawn with probability ``softmax(beta * reward)`` among the K, the
    next among the rest, and so on (Gumbel-perturbed sorting, which samples the same law).

    Args:
        reward: ``(n,)`` hidden reward of every response.
        groups: ``(m, K)`` response indices offered in each ranking query (distinct per row).
        beta: Rationality of the rankers (``inf``: always the true order).
        rng: Seed or ``np.random.Generator``.

    Returns:
        ``(m, K)`` the same indices, best first.
    """
    try:
        raw = np.asarray(reward)
    except (TypeError, ValueError) as error:
        raise TypeError(f"reward: expected (n,) finite real rewards, got {reward!r:.60}") from error
    if raw.dtype.kind not in "iuf":
        raise TypeError(f"reward: expected (n,) finite real rewards, got dtype {raw.dtype}")
    reward = raw.astype(float)
    if reward.ndim != 1 or not np.all(np.isfinite(reward)):
        raise ValueError(f"reward: expected (n,) finite real rewards, got {raw.dtype} {raw.shape}")
    try:
        groups = np.asarray(groups)
    except (TypeError, ValueError) as error:
        raise TypeError(
            f"groups: expected (m, K >= 2) integer indices, got {groups!r:.60}"
        ) from error
    if groups.ndim != 2 or groups.dtype.kind not in "iu" or groups.shape[1] < 2:
        raise ValueError(f"groups: expected (m, K >= 2) integer indices, got {groups.shape}")
    if groups.size and (groups.min() < 0 or groups.max() >= len(reward)):
        raise ValueError(f"groups: indices must lie in [0, {len(reward)})")
    if any(len(set(row)) != len(row) for row in groups.tolist()):
        raise ValueError("groups: a ranking query offers each response at most once")
    if isinstance(beta, bool) or not isinstance(beta, (int, float, np.number)) or not beta > 0:
        raise ValueError(f"beta: expected a positive rationality, got {beta!r}")
    rng = as_rng(rng)
    utility = reward[groups]
    if np.isfinite(beta):
        with np.errstate(over="ignore"):  # an overflow to +-inf keeps the order of the rest
            utility = beta * utility + rng.gumbel(size=groups.shape)
    order = np.argsort(-utility, axis=1, kind="stable")
    return np.take_along_axis(groups, order, axis=1)
