"""The map of rewardlearn: how data flows between its layers (drawn for the docs)."""

import matplotlib.pyplot as plt
from matplotlib.patches import FancyBboxPatch

BOXES = {
    "environment\nrl.envs": (0.0, 3.0),
    "trajectories\nrl.data": (2.2, 3.0),
    "features Φ (n, d)": (4.4, 3.0),
    "person or simulated\nteacher\nrl.humans · rl.teachers": (4.4, 1.8),
    "feedback items\nrl.feedback": (6.6, 1.8),
    "planner\nrl.planning": (0.0, 1.8),
    "reward (w or network)\nrl.rewards": (2.2, 0.6),
    "inference\nrl.inference · rl.algorithms": (4.4, 0.6),
    "policy": (0.0, 0.6),
    "metrics\nrl.metrics": (0.0, -0.6),
    "belief": (6.6, 0.6),
    "acquisition\nrl.active": (6.6, -0.6),
    "next query": (4.4, -0.6),
}
ARROWS = [
    ("environment\nrl.envs", "trajectories\nrl.data", "rollouts"),
    ("trajectories\nrl.data", "features Φ (n, d)", "features"),
    ("features Φ (n, d)", "person or simulated\nteacher\nrl.humans · rl.teachers", ""),
    ("person or simulated\nteacher\nrl.humans · rl.teachers", "feedback items\nrl.feedback", ""),
    ("feedback items\nrl.feedback", "belief", ""),
    ("feedback items\nrl.feedback", "inference\nrl.inference · rl.algorithms", ""),
    ("inference\nrl.inference · rl.algorithms", "reward (w or network)\nrl.rewards", ""),
    ("reward (w or network)\nrl.rewards", "planner\nrl.planning", ""),
    ("environment\nrl.envs", "planner\nrl.planning", ""),
    ("planner\nrl.planning", "policy", ""),
    ("policy", "metrics\nrl.metrics", "EVD, alignment"),
    ("belief", "acquisition\nrl.active", ""),
    ("acquisition\nrl.active", "next query", ""),
    ("next query", "person or simulated\nteacher\nrl.humans · rl.teachers", ""),
]


def draw():
    """Draw the data-flow picture on a new figure."""
    figure, axes = plt.subplots(figsize=(9.5, 5.2))
    for label, (x, y) in BOXES.items():
        box = FancyBboxPatch((x - 0.95, y - 0.38), 1.9, 0.76, boxstyle="round,pad=0.02",
                             facecolor="#e8f0fb", edgecolor="#3465a4")  # fmt: skip
        axes.add_patch(box)
        axes.text(x, y, label, ha="center", va="center", fontsize=8)
    for start, end, label in ARROWS:
        (x0, y0), (x1, y1) = BOXES[start], BOXES[end]
        axes.annotate("", xy=(x1, y1), xytext=(x0, y0),
                      arrowprops={"arrowstyle": "->", "color": "#555", "shrinkA": 22,
                                  "shrinkB": 22})  # fmt: skip
        if label:
            axes.text((x0 + x1) / 2, (y0 + y1) / 2 + 0.12, label, ha="center", fontsize=7,
                      color="#555")  # fmt: skip
    axes.set_xlim(-1.1, 7.7)
    axes.set_ylim(-1.1, 3.5)
    axes.axis("off")
    axes.set_title("How data flows through rewardlearn")
    figure.tight_layout()
    return figure


draw()
