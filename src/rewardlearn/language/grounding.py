"""From a sentence to the feature-space change it asks for, and to language feedback.

A :class:`LatentSpace` places sentences and trajectory differences in one latent space; a
reward over the task's features needs, instead, each sentence's direction in feature space.
:class:`SentenceGrounding` is the linear map from a sentence's embedding to that direction:
the latent space's sentence head ``z(u) = W e(u) + b`` followed by the least-squares map
``(M, c)`` from the latents of sentences said about pairs to those pairs' (standardised)
feature differences, so

    delta(u) = normalise((W e(u) + b) M + c),

a unit vector over the d features. It needs numpy only once fitted (the sentence encoder
still embeds), saves to a small ``.npz`` file, and turns what a person said about pairs into
:class:`rewardlearn.feedback.LanguageComparison` answers (:meth:`SentenceGrounding.comparisons`):
the alternatives are the task's vocabulary of one sentence per meaning, the sentence said
taking the place of the vocabulary sentence nearest its direction.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from rewardlearn._validation import as_float_array
from rewardlearn.feedback.language import LanguageComparison
from rewardlearn.language.encoders import EMBEDDING_DIM, SentenceEncoder, check_sentences

__all__ = ["SentenceGrounding"]


def _unit_rows(vectors: np.ndarray) -> np.ndarray:
    norms = np.linalg.norm(vectors, axis=1, keepdims=True)
    return vectors / np.maximum(norms, 1e-12)


class SentenceGrounding:
    """A linear map from sentence embeddings to unit feature-space directions (see the module).

    Args:
        weights: ``(384, d)`` map of the embedding.
        bias: ``(d,)`` its offset.
        feature_names: The d features' names.
        vocabulary: The sentences a person could have said instead (one per meaning), the
            alternatives of :meth:`comparisons`; at least two.
        encoder: The sentence encoder (a new :class:`SentenceEncoder` if None).
    """

    def __init__(self, weights, bias, feature_names, vocabulary, encoder=None):
        weights = as_float_array(weights, "weights", ndim=2)
        if weights.shape[0] != EMBEDDING_DIM or weights.shape[1] < 1:
            raise ValueError(f"weights: expected ({EMBEDDING_DIM}, d), got {weights.shape}")
        bias = as_float_array(bias, "bias", ndim=1)
        if bias.shape != (weights.shape[1],):
            raise ValueError(f"bias: expected ({weights.shape[1]},), got {bias.shape}")
        names = tuple(feature_names)
        if len(names) != weights.shape[1] or not all(isinstance(n, str) for n in names):
            raise ValueError(f"feature_names: expected {weights.shape[1]} strings, got {names}")
        vocabulary = check_sentences(vocabulary, "vocabulary")
        if len(vocabulary) < 2:
            raise ValueError("vocabulary: expected at least two sentences")
        if encoder is not None and not isinstance(encoder, SentenceEncoder):
            raise TypeError(f"encoder: expected a SentenceEncoder, got {type(encoder).__name__}")
        self.weights, self.bias = weights, bias
        self.feature_names, self.vocabulary = names, vocabulary
        self.encoder = encoder
        self._vocabulary_directions = None

    @classmethod
    def from_latent_space(cls, space, sentences, changes, *, feature_names,
                          vocabulary) -> SentenceGrounding:  # fmt: skip
        """The grounding of a fitted :class:`LatentSpace`, fitted on described pairs.

        ``M`` and an offset ``c`` are the least-squares map from each sentence's latent
        ``W e(u) + b`` to the (standardised) feature change of the pair it was said about,
        so ``delta(u) = normalise((W e(u) + b) M + c)``: a sentence means the change of the
        pairs it describes.

        Args:
            space: The fitted latent space (its encoder is kept).
            sentences: m sentences said about pairs (m > k).
            changes: ``(m, d)`` the feature change ``(Phi_B - Phi_A) / scale`` of each pair.
            feature_names: The d features' names.
            vocabulary: One sentence per meaning, the alternatives of :meth:`comparisons`.
        """
        changes = as_float_array(changes, "changes", ndim=2)
        head_weights, head_bias = space.sentence_head_
        embedded = space._encoder.encode(sentences).astype(np.float64)
        if len(embedded) != len(changes):
            raise ValueError(f"changes: expected {len(embedded)} rows, got {changes.shape}")
        latent = embedded @ head_weights.T + head_bias  # (m, k)
        design = np.column_stack([latent, np.ones(len(latent))])
        solution, *_ = np.linalg.lstsq(design, changes, rcond=None)  # (k + 1, d)
        decoder, offset = solution[:-1], solution[-1]
        return cls(head_weights.T.astype(np.float64) @ decoder, head_bias @ decoder + offset,
                   feature_names, vocabulary, encoder=space.encoder)  # fmt: skip

    @property
    def n_features(self) -> int:
        """Number of features d."""
        return self.weights.shape[1]

    def _encoder(self) -> SentenceEncoder:
        if self.encoder is None:
            self.encoder = SentenceEncoder()
        return self.encoder

    def directions(self, sentences, *, name: str = "sentences") -> np.ndarray:
        """``(n, d)`` unit feature-space direction of each sentence."""
        embedded = self._encoder().encode(sentences, name=name).astype(np.float64)
        return _unit_rows(embedded @ self.weights + self.bias)

    def vocabulary_directions(self) -> np.ndarray:
        """``(K, d)`` directions of the vocabulary (computed once)."""
        if self._vocabulary_directions is None:
            self._vocabulary_directions = self.directions(self.vocabulary, name="vocabulary")
        return self._vocabulary_directions

    def scores(self, pairs, sentences) -> np.ndarray:
        """``(m,)`` ``delta(u) . (Phi_B - Phi_A)``: positive where a sentence favours B.

        Args:
            pairs: ``(m, 2, d)`` features of A and B.
            sentences: m sentences, one per pair.
        """
        pairs = self._pairs(pairs)
        directions = self.directions(sentences)
        if len(directions) != len(pairs):
            raise ValueError(f"sentences, pairs: expected one sentence per pair ({len(pairs)})")
        return np.einsum("md,md->m", directions, pairs[:, 1] - pairs[:, 0])

    def _pairs(self, pairs) -> np.ndarray:
        array = as_float_array(pairs, "pairs", ndim=(2, 3))
        array = array[None] if array.ndim == 2 else array
        if array.shape[1:] != (2, self.n_features):
            raise ValueError(f"pairs: expected (m, 2, {self.n_features}), got {array.shape}")
        return array

    def comparisons(self, pairs, sentences, *, beta: float = 1.0) -> LanguageComparison:
        """What was said about each pair as language feedback.

        The alternatives of each answer are the vocabulary's directions; the sentence said
        replaces the vocabulary sentence of most similar direction, which is the answer.

        Args:
            pairs: ``(m, 2, d)`` features of trajectories A and B the person saw.
            sentences: m sentences, each saying how B should differ from A.
            beta: Rationality.
        """
        pairs = self._pairs(pairs)
        sentences = check_sentences(sentences)
        if len(sentences) != len(pairs):
            raise ValueError(
                f"sentences, pairs: expected one sentence per pair ({len(pairs)}), "
                f"got {len(sentences)}"
            )
        said = self.directions(sentences)
        vocabulary = self.vocabulary_directions()
        chosen = np.argmax(said @ vocabulary.T, axis=1)
        candidates = np.repeat(vocabulary[None], len(pairs), axis=0)
        candidates[np.arange(len(pairs)), chosen] = said
        return LanguageComparison.from_pairs(pairs, candidates, chosen, beta=beta,
                                             sentences=sentences)  # fmt: skip

    def save(self, path) -> None:
        """Write the grounding to ``path`` (a ``.npz`` file)."""
        meta = json.dumps({"feature_names": list(self.feature_names),
                           "vocabulary": self.vocabulary})  # fmt: skip
        np.savez(Path(path), weights=self.weights, bias=self.bias, meta=np.array(meta))

    @classmethod
    def load(cls, path, encoder=None) -> SentenceGrounding:
        """A grounding saved by :meth:`save`.

        Raises:
            ValueError: If the file is not a saved grounding.
        """
        try:
            with np.load(Path(path), allow_pickle=False) as data:
                weights, bias = data["weights"], data["bias"]
                meta = json.loads(str(data["meta"]))
            names, vocabulary = meta["feature_names"], meta["vocabulary"]
        except (OSError, KeyError, ValueError, TypeError) as error:
            raise ValueError(f"path: {path} is not a saved sentence grounding ({error})") from None
        return cls(weights, bias, names, vocabulary, encoder=encoder)
