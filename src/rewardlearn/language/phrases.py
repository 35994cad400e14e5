"""Synthetic comparative language: what a simulated person says about how two trajectories differ.

A *meaning* is a feature and a direction, ``(i, +1)`` for "more of feature i" and ``(i, -1)``
for "less of it". Each meaning has paraphrases, split into those a latent space is trained
on and a held-out set it never sees, so that alignment is measured on new wording, as in
Yang et al. (CoRL 2024, "Trajectory improvement and reward learning from comparative
language feedback"). A sentence says how trajectory B differs from trajectory A, in the
imperative a person uses to ask for a change ("drive faster": B is faster than A).

:func:`describe_differences` is the simulated describer of training data: it names the
feature on which the pair differs most (in units of the feature's spread) and the direction
of B's difference. :func:`meaning_directions` turns meanings into feature-space directions.
"""

from __future__ import annotations

import itertools
import re
from dataclasses import dataclass

import numpy as np

from rewardlearn._validation import as_float_array, as_rng, check_positive_int

__all__ = [
    "DRIVER_LANGUAGE",
    "REACHER_LANGUAGE",
    "LanguageTask",
    "check_meanings",
    "describe_differences",
    "expand",
    "meaning_directions",
]

SPLITS = ("train", "heldout", "hard")


def expand(pattern: str) -> list[str]:
    """Every sentence a pattern spells, ``{a|b}`` standing for either alternative.

    ``expand("{Drive|Go} {faster|quicker}.")`` gives the four sentences of the product.
    """
    parts = re.split(r"\{([^{}]*)\}", pattern)
    choices = [part.split("|") if i % 2 else [part] for i, part in enumerate(parts)]
    return [re.sub(r"\s+", " ", "".join(words)).strip() for words in itertools.product(*choices)]


@dataclass(frozen=True)
class LanguageTask:
    """The words of one task: its features and the paraphrases of each meaning.

    Attributes:
        name: The task's name.
        feature_names: The d features a trajectory's feature vector holds, in order.
        phrases: For each feature, ``(more, less)``, each side ``(patterns, heldout,
            hard)``: the patterns (see :func:`expand`) whose sentences say B has more (or
            less) of the feature than A, trained on; held-out rewordings of the same
            meaning (synonyms, other word order), none of which a pattern spells; and hard
            held-out sentences, idioms and negations ("don't go so fast"), on which a
            frozen sentence encoder is known to stumble.
    """

    name: str
    feature_names: tuple[str, ...]
    phrases: tuple

    def __post_init__(self) -> None:
        if len(self.phrases) != len(self.feature_names):
            raise ValueError("phrases: expected one (more, less) pair per feature")
        seen: set[str] = set()
        for feature, sides in zip(self.feature_names, self.phrases, strict=True):
            for patterns, heldout, hard in sides:
                train = {text for pattern in patterns for text in expand(pattern)}
                apart = set(heldout) | set(hard)
                if not train or not heldout or not hard or train & apart or seen & train:
                    raise ValueError(
                        f"phrases: {feature!r} needs training and held-out sentences, apart "
                        "and not shared with another meaning"
                    )
                seen |= train

    @property
    def n_features(self) -> int:
        """Feature dimension d."""
        return len(self.feature_names)

    @property
    def meanings(self) -> np.ndarray:
        """``(2d, 2)`` every meaning as (feature, sign): ``(0, +1), (0, -1), (1, +1), ...``."""
        return np.array([(i, sign) for i in range(self.n_features) for sign in (1, -1)])

    def paraphrases(self, feature: int, sign: int, split: str = "train") -> tuple[str, ...]:
        """The paraphrases of meaning ``(feature, sign)`` in ``split``."""
        if split not in SPLITS:
            raise ValueError(f"split: expected one of {SPLITS}, got {split!r}")
        patterns, heldout, hard = self.phrases[int(feature)][0 if sign > 0 else 1]
        if split != "train":
            return tuple(heldout if split == "heldout" else hard)
        return tuple(dict.fromkeys(text for pattern in patterns for text in expand(pattern)))

    def canonical(self) -> list[str]:
        """The first paraphrase of every meaning, in the order of :attr:`meanings`."""
        return [self.paraphrases(i, sign)[0] for i, sign in self.meanings]

    def sentences(self, meanings, rng=None, split: str = "train") -> list[str]:
        """One paraphrase of each meaning ``(m, 2)``, drawn uniformly from ``split``."""
        rows = check_meanings(meanings, self.n_features)
        if split not in SPLITS:
            raise ValueError(f"split: expected one of {SPLITS}, got {split!r}")
        rng = as_rng(rng)
        return [
            str(rng.choice(self.paraphrases(feature, sign, split)))
            for feature, sign in rows.tolist()
        ]


def check_meanings(meanings, n_features: int, name: str = "meanings") -> np.ndarray:
    """``meanings`` as an ``(m, 2)`` int64 array of (feature in [0, d), sign +1 or -1)."""
    array = np.asarray(meanings) if not isinstance(meanings, (str, bytes)) else np.array(None)
    if array.ndim == 1 and array.shape == (2,):
        array = array[None]
    if array.dtype.kind not in "iu" or array.ndim != 2 or array.shape[1] != 2:
        raise ValueError(f"{name}: expected an (m, 2) array of integer (feature, sign) rows")
    if array.size and (array[:, 0].min() < 0 or array[:, 0].max() >= n_features):
        raise ValueError(f"{name}: expected features in [0, {n_features})")
    if not np.all(np.isin(array[:, 1], (-1, 1))):
        raise ValueError(f"{name}: expected signs +1 or -1")
    return array.astype(np.int64)


def describe_differences(differences, scale=None) -> np.ndarray:
    """``(m, 2)`` the meaning a describer gives each feature difference ``(m, d)``.

    The describer names the feature of largest ``|difference| / scale`` and the sign of B's
    difference there.

    Args:
        differences: ``(m, d)`` feature differences ``Phi_B - Phi_A``.
        scale: ``(d,)`` each feature's typical spread (default: ones).
    """
    delta = as_float_array(differences, "differences", ndim=2)
    scale = np.ones(delta.shape[1]) if scale is None else as_float_array(scale, "scale", ndim=1)
    if scale.shape != (delta.shape[1],) or np.any(scale <= 0):
        raise ValueError(f"scale: expected {delta.shape[1]} positive numbers, got {scale}")
    feature = np.argmax(np.abs(delta) / scale, axis=1)
    sign = np.where(delta[np.arange(len(delta)), feature] >= 0, 1, -1)
    return np.stack([feature, sign], axis=1)


def meaning_directions(meanings, n_features: int) -> np.ndarray:
    """``(m, d)`` unit feature-space direction of each meaning ``(m, 2)``."""
    n_features = check_positive_int(n_features, "n_features")
    rows = check_meanings(meanings, n_features)
    directions = np.zeros((len(rows), n_features))
    directions[np.arange(len(rows)), rows[:, 0]] = rows[:, 1]
    return directions


DRIVER_LANGUAGE = LanguageTask(
    name="driver",
    feature_names=("lane keeping", "speed", "heading", "collision"),
    phrases=(
        (  # lane keeping: exp(-30 (distance to the nearest lane centre)^2)
            (("{Stay|Keep|Remain} {in|inside|within} {your|the|a} lane.",
              "{Keep to|Stick to|Hold} the {middle|centre|center} of {your|the|a} lane.",
              "{Stay|Keep} {centred|centered} in {your|the} lane.",
              "{Drive|Steer} {in|along} the {middle|centre} of {the|a} lane.",
              "Follow the lane {more closely|better}."),
             ("Drive down the centre of your lane.", "Stay well inside the lane.",
              "Keep the car centred between the lane lines.", "Track the lane's middle."),
             ("Ride along the lane centre.", "Don't leave your lane.",
              "Keep between the lane markings.", "Hold the lane line to line.")),
            (("{Drift|Wander|Stray} {out of|away from} {your|the} lane.",
              "{Drive|Steer} between the lanes.",
              "{Leave|Abandon} the {middle|centre|center} of {your|the} lane.",
              "{Move|Get} off the {middle|centre} of {the|your} lane.",
              "{Cross|Straddle} the lane {lines|markings}."),
             ("Move out of the lane you are in.", "Drift towards the lane lines.",
              "Steer away from the centre of the lane.", "Run along the lane divider."),
             ("Let the car sit on the lane divider.", "Stop keeping to the lane.",
              "Ride on the line between two lanes.", "Weave out of the lane.")),
        ),
        (  # speed: (v - 1)^2, so more of it is slower
            (("{Drive|Go|Move} {slower|more slowly}.", "Slow down{| a bit| a little}.",
              "{Reduce|Lower|Decrease} {your|the} speed.",
              "Ease off the {accelerator|gas}.", "Brake {more|harder}."),
             ("Go a little more slowly.", "Drive at a lower speed.", "Cut your speed.",
              "Slow the car down."),
             ("Take it easier on the speed.", "Don't go so fast.", "Hit the brakes.",
              "Ease up.")),
            (("{Drive|Go|Move} {faster|quicker|more quickly}.", "Speed up{| a bit| a little}.",
              "{Increase|Raise} {your|the} speed.", "Accelerate {more|harder}.",
              "Pick up {the|your} pace."),
             ("Go a little more quickly.", "Drive at a higher speed.",
              "Increase the pace.", "Make the car go faster."),
             ("Put your foot down.", "Don't dawdle.", "Hurry up.", "Step on the gas.")),
        ),
        (  # heading: sin(theta), the share of the motion along the road
            (("{Point|Aim} {straight|directly} {up|along|down} the road.",
              "Keep {the car|your car|the nose} {facing|pointing} {forward|ahead}.",
              "Drive {straight|directly} {ahead|forward}.",
              "{Stop|Quit} turning {sideways|to the side}.",
              "Keep {your|the} heading straight."),
             ("Keep the car pointed straight forward.", "Face straight ahead.",
              "Drive straight along the road.", "Keep the nose aimed up the road."),
             ("Head the way the road runs.", "Don't angle the car.",
              "Line the car up with the road.", "Stay parallel to the lanes.")),
            (("{Turn|Steer|Swerve} {more|harder} to the side.",
              "{Point|Aim} {the car|your car} across the {road|lanes}.",
              "Face {sideways|across the road} more.",
              "{Angle|Turn} away from the {road|driving} direction.",
              "{Veer|Swing} off the straight line."),
             ("Turn the car sideways.", "Steer more across the road.",
              "Point the nose to the side.", "Angle the car away from straight ahead."),
             ("Cut across the road at an angle.", "Don't drive straight.",
              "Twist the car sideways.", "Steer diagonally.")),
        ),
        (  # collision: exp(-(7 dx^2 + 3 dy^2)) with the other car
            (("{Get|Drive|Move} {closer to|nearer to|nearer} the other {car|vehicle}.",
              "{Move|Head} towards the {blue|other} car.",
              "Close the gap to the {other|blue} {car|vehicle}.",
              "{Stay|Keep} close {behind|to} the other {car|vehicle}.",
              "{Approach|Tailgate} the other {car|vehicle}."),
             ("Drive up close to the other car.", "Go nearer the blue vehicle.",
              "Reduce the distance to the other car.", "Come close to the other vehicle."),
             ("Crowd the blue car.", "Don't leave so much room to the other car.",
              "Sit right on the other car's bumper.", "Squeeze up against the other car.")),
            (("{Keep|Stay} {away|clear} from the other {car|vehicle}.",
              "Give the {blue|other} car more {room|space}.",
              "Keep {your|a safe} distance from the other {car|vehicle}.",
              "{Avoid|Steer clear of} the other {car|vehicle}.",
              "Leave more {space|room} {to|for} the other {car|vehicle}."),
             ("Stay far from the other car.", "Keep well away from the blue vehicle.",
              "Increase the distance to the other car.", "Give the other vehicle room."),
             ("Don't get near the blue car.", "Back off from the other car.",
              "Stop crowding the other vehicle.", "Pass the other car at a wide berth.")),
        ),
    ),
)  # fmt: skip
"""The Driver task (:mod:`rewardlearn.envs.driver`): lane keeping, speed, heading, collision."""

REACHER_LANGUAGE = LanguageTask(
    name="reacher",
    feature_names=("distance to target", "effort", "fingertip speed"),
    phrases=(
        (  # mean distance from the fingertip to the target
            (("{Stay|Keep} {further|farther} {from|away from} the {target|goal}.",
              "{Move|Pull} {the arm|the fingertip|your hand} away from the {target|goal}.",
              "Keep {your|the} distance from the {target|goal}.",
              "Stop reaching {for|towards} the {target|goal}."),
             ("Keep the fingertip far from the target.", "Move away from the goal.",
              "Hold the arm further from the target."),
             ("Miss the target by more.", "Don't go near the goal.",
              "Hold the tip well off the target.")),
            (("{Get|Move} {closer to|nearer to|nearer} the {target|goal}.",
              "{Reach|Touch} the {target|goal}.",
              "Bring {the fingertip|the tip|your hand} {to|onto} the {target|goal}.",
              "{Approach|Close in on} the {target|goal}."),
             ("Move the fingertip onto the target.", "Go nearer to the goal.",
              "Reach closer to the target."),
             ("Put the tip right on the dot.", "Home in on the goal.",
              "Land on the target.")),
        ),
        (  # mean squared torque
            (("{Push|Press|Drive} harder.", "Use more {force|power|torque}.",
              "Apply {stronger|bigger} torques.", "Put more effort {in|into it}.",
              "Work the {motors|joints} {more|harder}."),
             ("Apply more torque.", "Use stronger force.", "Push the joints harder."),
             ("Exert yourself more.", "Don't hold back on the motors.",
              "Crank up the torque.")),
            (("Use less {force|power|torque}.", "{Be|Move} {gentler|more gently}.",
              "Apply {softer|smaller} torques.", "{Save|Conserve} energy.",
              "Go easy on the {motors|joints}."),
             ("Apply less torque.", "Use weaker force.", "Push the joints more gently."),
             ("Relax the joints.", "Don't strain the motors.", "Spend less effort.")),
        ),
        (  # mean fingertip speed
            (("Move {the arm|your arm|the fingertip} {faster|more quickly}.",
              "Swing {faster|more quickly}.", "Speed up the {motion|movement}.",
              "Make {faster|quicker} {motions|movements}.", "Be quicker."),
             ("Get the arm moving quickly.", "Make the motion faster.",
              "Swing the arm faster."),
             ("Whip the arm around.", "Hurry the movement.", "Don't dawdle with the arm.")),
            (("Move {the arm|your arm|the fingertip} {slower|more slowly}.",
              "Slow {the motion|the movement|the arm} down.",
              "Make {slower|calmer|smoother} {motions|movements}.",
              "Hold {the arm|your arm} steadier.", "Be less jerky."),
             ("Get the arm moving slowly.", "Make the motion slower.",
              "Swing the arm slower."),
             ("Calm the swinging.", "Don't rush the arm.", "Ease the arm along.")),
        ),
    ),
)  # fmt: skip
"""MuJoCo's Reacher-v5: distance to the target, effort, fingertip speed."""
