"""Time to take one typed sentence on the Driver domain, in process, against a 100 ms target.

Each answer is checked (the sentence encoded: an unknown script is refused), stored, turned
into a language comparison, folded into the belief, and the next pair is chosen by the
acquisition function: everything between the person pressing Enter and the next query.
Sessions of ``--answers`` answers each, every sentence new to the encoder's cache (people
seldom type the same sentence twice), then the same again with sentences already cached.
Loading the encoder, once per process, is timed apart.

    python benchmarks/language_answers.py [--sessions 2] [--answers 30] [--threads 1]
"""

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from rewardlearn.humans import SessionManager
from rewardlearn.humans.domains import make_domain

TARGET_MS = 100.0
SENTENCES = (
    "Drive faster.", "Go a bit quicker", "speed up please", "you are too slow, hurry",
    "Slow down.", "take it easier on the speed", "less speed", "brake a little",
    "Keep away from the other car.", "don't get so close to the blue car",
    "give the other car more room", "stay further from that car",
    "Get closer to the other car.", "follow the blue car more closely",
    "Stay in your lane.", "keep to the middle of a lane", "don't drift between lanes",
    "stay on the road", "Drift out of your lane.", "change lanes more",
    "Point straight up the road.", "steer less", "keep the car pointing forward",
    "don't zigzag", "Turn more to the side.", "swerve more", "turn harder",
    "drive more carefully", "be more aggressive", "go straight and fast",
    "keep your lane and slow down", "pass the blue car on the left",
)  # fmt: skip


def session_times(manager, sentences, seed: int) -> list[float]:
    """Seconds of each answer of one session, one sentence per answer."""
    token = manager.create(query="language", seed=seed)
    state = manager.state(token)
    took = []
    for sentence in sentences:
        started = time.perf_counter()
        state = manager.answer(token, state["query"]["id"], {"sentence": sentence})
        took.append(time.perf_counter() - started)
    return took


def line(name: str, took: list[float]) -> str:
    ms = np.asarray(took) * 1e3
    p50, p95 = np.percentile(ms, [50, 95])
    verdict = "within" if p95 < TARGET_MS else "over"
    return (f"{name:28s} {len(ms):4d} {p50:8.1f} {p95:8.1f} {ms.max():8.1f}   "
            f"p95 {verdict} the {TARGET_MS:.0f} ms target")  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sessions", type=int, default=2)
    parser.add_argument("--answers", type=int, default=30)
    parser.add_argument("--threads", type=int, default=1, help="torch threads (default 1)")
    arguments = parser.parse_args()
    import torch

    torch.set_num_threads(arguments.threads)
    started = time.perf_counter()
    grounding = make_domain("driver").language_grounding
    grounding.vocabulary_directions()
    print(f"encoder and grounding loaded in {time.perf_counter() - started:.1f} s "
          f"(once per process; torch threads {arguments.threads})")  # fmt: skip
    n = arguments.answers
    new, cached = [], []
    with tempfile.TemporaryDirectory() as folder:
        manager = SessionManager(Path(folder) / "language.db", {"queries": n})
        for s in range(arguments.sessions):
            # sentences the encoder has not seen: the list, numbered per session and answer
            typed = [f"{SENTENCES[k % len(SENTENCES)]} ({s + 1}.{k + 1})" for k in range(n)]
            new += session_times(manager, typed, seed=s)
        grounding.directions(list(SENTENCES))  # now in the encoder's cache
        for s in range(arguments.sessions):
            typed = [SENTENCES[k % len(SENTENCES)] for k in range(n)]
            cached += session_times(manager, typed, seed=100 + s)
    print(f"{'answers':28s} {'n':>4s} {'p50 ms':>8s} {'p95 ms':>8s} {'max ms':>8s}")
    print(line("new sentences", new))
    print(line("sentences already encoded", cached))


if __name__ == "__main__":
    main()
