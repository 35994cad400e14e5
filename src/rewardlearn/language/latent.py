"""A shared latent space of trajectory differences and comparative sentences.

After Yang et al. (CoRL 2024, "Trajectory improvement and reward learning from comparative
language feedback", section 4.1): a per-step encoder maps each (state, action) step to k
numbers and a trajectory's latent ``phi(tau)`` is their average over its steps; a linear
head maps the frozen embedding of a sentence (:class:`SentenceEncoder`) to ``z(u)``, also k
numbers. Both are trained so that the difference ``phi(tau_B) - phi(tau_A)`` of a pair points
the way of the sentence u that says how B differs from A, with a contrastive (InfoNCE,
Oord et al. 2018) objective over a batch of b pairs and their sentences:

    s_ij = cos(phi(tau_B^i) - phi(tau_A^i), z(u_j)) / temperature,
    L = CE(softmax_j s_ij, t_i) + CE(softmax_i s_ij, t_j),

where the target ``t_i`` spreads evenly over the sentences of the batch that share the
pair's label (a paraphrase of the same meaning is not a negative). A sentence favours B
over A when ``cos(phi(tau_B) - phi(tau_A), z(u)) > 0``.

torch is imported when this module is.
"""

from __future__ import annotations

import numpy as np
import torch

from rewardlearn._validation import as_float_array, as_rng, check_positive, check_positive_int
from rewardlearn.language.encoders import EMBEDDING_DIM, SentenceEncoder, check_sentences

__all__ = ["LatentSpace", "check_pairs"]


def check_pairs(pairs, n: int, name: str = "pairs") -> np.ndarray:
    """``pairs`` as an ``(m, 2)`` int64 array of distinct indices into n trajectories."""
    array = np.asarray(pairs)
    if array.dtype.kind not in "iu" or array.ndim != 2 or array.shape[1] != 2:
        raise ValueError(f"{name}: expected an (m, 2) array of integer indices, got {array!r}")
    if array.size and (array.min() < 0 or array.max() >= n):
        raise ValueError(f"{name}: expected indices in [0, {n}), got {array.min()}..{array.max()}")
    if np.any(array[:, 0] == array[:, 1]):
        raise ValueError(f"{name}: a pair must hold two different trajectories")
    return array.astype(np.int64)


def _as_steps(steps, name: str = "steps") -> np.ndarray:
    array = as_float_array(steps, name, ndim=3)
    if array.shape[0] == 0 or array.shape[1] == 0 or array.shape[2] == 0:
        raise ValueError(f"{name}: expected (n, T, p) with n, T, p >= 1, got {array.shape}")
    return array


class _StepEncoder(torch.nn.Module):
    def __init__(self, inputs: int, hidden: int, latent: int, mean, std):
        super().__init__()
        self.register_buffer("mean", torch.as_tensor(mean, dtype=torch.float32))
        self.register_buffer("std", torch.as_tensor(std, dtype=torch.float32))
        self.net = torch.nn.Sequential(
            torch.nn.Linear(inputs, hidden), torch.nn.ReLU(),
            torch.nn.Linear(hidden, hidden), torch.nn.ReLU(),
            torch.nn.Linear(hidden, latent),
        )  # fmt: skip

    def forward(self, steps: torch.Tensor) -> torch.Tensor:
        """``(n, T, p)`` steps to ``(n, k)`` trajectory latents (the steps' average)."""
        return self.net((steps - self.mean) / self.std).mean(dim=1)


class LatentSpace:
    """Trajectory and sentence encoders trained into one latent space (see the module).

    Args:
        latent_dim: k, numbers in a latent.
        hidden: Hidden units of the per-step encoder's two layers.
        temperature: Of the contrastive objective.
        epochs: Passes over the training pairs.
        batch_size: Pairs per contrastive batch.
        learning_rate: Adam's.
        encoder: The frozen sentence encoder (a new :class:`SentenceEncoder` if None).
        random_state: Seed or generator for initial weights and batches.

    Attributes:
        step_encoder_: The per-step encoder (a torch module), after :meth:`fit`.
        sentence_head_: ``(weights (k, 384), bias (k,))`` of the linear sentence head.
        losses_: The mean objective of each epoch.
    """

    def __init__(
        self,
        latent_dim: int = 16,
        hidden: int = 64,
        temperature: float = 0.1,
        epochs: int = 40,
        batch_size: int = 256,
        learning_rate: float = 3e-3,
        encoder: SentenceEncoder | None = None,
        random_state=None,
    ):
        self.latent_dim = latent_dim
        self.hidden = hidden
        self.temperature = temperature
        self.epochs = epochs
        self.batch_size = batch_size
        self.learning_rate = learning_rate
        self.encoder = encoder
        self.random_state = random_state

    @property
    def _encoder(self) -> SentenceEncoder:
        if self.encoder is None:
            self.encoder = SentenceEncoder()
        elif not isinstance(self.encoder, SentenceEncoder):
            raise TypeError(
                f"encoder: expected a SentenceEncoder, got {type(self.encoder).__name__}"
            )
        return self.encoder

    def fit(self, steps, pairs, sentences, labels=None) -> LatentSpace:
        """Train both encoders on pairs of trajectories and the sentences said about them.

        Args:
            steps: ``(n, T, p)`` per-step inputs of n trajectories (T steps of p numbers).
            pairs: ``(m, 2)`` indices (A, B) into the trajectories.
            sentences: m sentences, each saying how B differs from A.
            labels: ``(m,)`` integers, equal for sentences of one meaning (default: equal
                for equal text), so that paraphrases are not each other's negatives.

        Returns:
            self.
        """
        k = check_positive_int(self.latent_dim, "latent_dim")
        hidden = check_positive_int(self.hidden, "hidden")
        epochs = check_positive_int(self.epochs, "epochs")
        batch = check_positive_int(self.batch_size, "batch_size")
        temperature = check_positive(self.temperature, "temperature")
        rate = check_positive(self.learning_rate, "learning_rate")
        steps = _as_steps(steps)
        pairs = check_pairs(pairs, len(steps))
        sentences = check_sentences(sentences)
        if len(sentences) != len(pairs) or len(pairs) < 2:
            raise ValueError(
                "sentences, pairs: expected one sentence per pair and at least 2 pairs, "
                f"got {len(sentences)} sentences for {len(pairs)} pairs"
            )
        labels = self._labels(labels, sentences)
        rng = as_rng(self.random_state)
        generator = torch.Generator().manual_seed(int(rng.integers(2**63 - 1)))
        flat = steps.reshape(-1, steps.shape[2])
        std = np.where(flat.std(axis=0) > 0, flat.std(axis=0), 1.0)
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(int(rng.integers(2**63 - 1)))
            model = _StepEncoder(steps.shape[2], hidden, k, flat.mean(axis=0), std)
            head = torch.nn.Linear(EMBEDDING_DIM, k)
        embeddings = torch.as_tensor(self._encoder.encode(sentences))
        data = torch.as_tensor(steps, dtype=torch.float32)
        index = torch.as_tensor(pairs)
        label = torch.as_tensor(labels)
        optimiser = torch.optim.Adam([*model.parameters(), *head.parameters()], lr=rate)
        self.losses_ = []
        for _ in range(epochs):
            order = torch.randperm(len(pairs), generator=generator)
            total = 0.0
            for start in range(0, len(pairs), batch):
                rows = order[start : start + batch]
                if len(rows) < 2:
                    continue
                a, b = index[rows, 0], index[rows, 1]
                difference = model(data[b]) - model(data[a])
                loss = _contrastive_loss(difference, head(embeddings[rows]), label[rows],
                                         temperature)  # fmt: skip
                optimiser.zero_grad()
                loss.backward()
                optimiser.step()
                total += float(loss.detach()) * len(rows)
            self.losses_.append(total / len(pairs))
        self.step_encoder_ = model.eval()
        self.sentence_head_ = (head.weight.detach().numpy().copy(),
                               head.bias.detach().numpy().copy())  # fmt: skip
        self.n_inputs_ = steps.shape[2]
        return self

    @staticmethod
    def _labels(labels, sentences: list[str]) -> np.ndarray:
        if labels is None:
            _, inverse = np.unique(np.array(sentences, dtype=object), return_inverse=True)
            return inverse.astype(np.int64)
        array = np.asarray(labels)
        if array.dtype.kind not in "iu" or array.shape != (len(sentences),):
            raise ValueError(f"labels: expected {len(sentences)} integers, got {array!r}")
        return array.astype(np.int64)

    def _fitted(self) -> None:
        if not hasattr(self, "step_encoder_"):
            raise ValueError("LatentSpace: call fit before encoding")

    def trajectory_latents(self, steps) -> np.ndarray:
        """``(n, k)`` latents ``phi(tau)`` of trajectories given as ``(n, T, p)`` steps."""
        self._fitted()
        steps = _as_steps(steps)
        if steps.shape[2] != self.n_inputs_:
            raise ValueError(
                f"steps: expected {self.n_inputs_} numbers per step, got {steps.shape}"
            )
        with torch.no_grad():
            chunks = [self.step_encoder_(torch.as_tensor(part, dtype=torch.float32)).numpy()
                      for part in np.array_split(steps, max(1, len(steps) // 4096))]  # fmt: skip
        return np.concatenate(chunks).astype(np.float64)

    def sentence_latents(self, sentences) -> np.ndarray:
        """``(m, k)`` unit latents ``z(u)`` of sentences."""
        self._fitted()
        weights, bias = self.sentence_head_
        z = self._encoder.encode(sentences).astype(np.float64) @ weights.T + bias
        return z / np.maximum(np.linalg.norm(z, axis=1, keepdims=True), 1e-12)

    def scores(self, latents, pairs, sentences) -> np.ndarray:
        """``(m,)`` cosine of each pair's latent difference with its sentence's latent.

        Args:
            latents: ``(n, k)`` trajectory latents (:meth:`trajectory_latents`).
            pairs: ``(m, 2)`` indices (A, B).
            sentences: m sentences; a positive score says the sentence favours B.
        """
        latents = as_float_array(latents, "latents", ndim=2)
        pairs = check_pairs(pairs, len(latents))
        z = self.sentence_latents(sentences)
        if len(z) != len(pairs):
            raise ValueError(
                f"sentences, pairs: expected one sentence per pair ({len(pairs)}), got {len(z)}"
            )
        difference = latents[pairs[:, 1]] - latents[pairs[:, 0]]
        norms = np.maximum(np.linalg.norm(difference, axis=1), 1e-12)
        return np.einsum("mk,mk->m", difference, z) / norms


def _contrastive_loss(difference, sentence, labels, temperature: float):
    """The symmetric InfoNCE of the module docstring, with label-shared targets."""
    a = torch.nn.functional.normalize(difference, dim=1)
    b = torch.nn.functional.normalize(sentence, dim=1)
    logits = a @ b.T / temperature
    same = (labels[:, None] == labels[None, :]).float()
    targets = same / same.sum(dim=1, keepdim=True)
    rows = -(targets * torch.log_softmax(logits, dim=1)).sum(dim=1).mean()
    columns = -(targets * torch.log_softmax(logits, dim=0)).sum(dim=0).mean()
    return 0.5 * (rows + columns)
