"""A study a researcher runs with participants, described by a TOML file.

``rewardlearn serve --study study.toml`` shows each participant the study's description and
instructions (and its consent text, if any) before the first query, asks the query kind the
file fixes, and at the end shows the completion code or links to the redirect address. The
participant's id is read from the start page's address (``?PROLIFIC_PID=...`` by default)
and kept with the session. The experimenter's page (``/experimenter?key=...``) lists every
session and exports every answer, with response times, skips and undos.

An example file::

    title = "Teach a car to drive"
    description = "A robot car is learning how you like it to drive."
    instructions = "You will see two drives at a time. Pick the one you prefer."
    consent = "I agree to take part, and that my answers are stored anonymously."
    completion_code = "C0DE42"
    redirect_url = "https://example.org/done?code=C0DE42"
    participant_parameter = "PROLIFIC_PID"
    experimenter_key = "a long secret of at least 16 characters"

    [settings]  # the session settings of rewardlearn.humans.DEFAULT_SETTINGS
    env = "driver"
    query = "comparison"
    queries = 15
    skips_count = false

Only ``title``, ``instructions`` and ``[settings]`` are required; without an
``experimenter_key`` a random one is made each time the file is loaded.
"""

from __future__ import annotations

import os
import re
import secrets
import sys
from dataclasses import dataclass, field
from pathlib import Path

from rewardlearn.humans.settings import check_settings

__all__ = ["Study", "load_study"]

_TEXTS = ("title", "description", "instructions", "consent", "completion_code", "redirect_url",
          "participant_parameter", "experimenter_key")  # fmt: skip
_REQUIRED = ("title", "instructions", "settings")
_MAX_TEXT = 20_000
MIN_KEY_LENGTH = 16


@dataclass(frozen=True)
class Study:
    """A checked study description (see the module docstring for each field).

    Attributes:
        title: Shown at the top of every page.
        instructions: Shown before the first query.
        settings: The session settings every participant gets, checked (the query kind is
            fixed by them).
        description: What the task is about, shown first ("" for none).
        consent: A text the participant must agree to before starting, or None.
        completion_code: Shown at the end, or None.
        redirect_url: An ``http(s)`` address linked at the end, or None.
        participant_parameter: The start page's address parameter holding the participant id.
        experimenter_key: The secret of the experimenter's page.
    """

    title: str
    instructions: str
    settings: dict
    description: str = ""
    consent: str | None = None
    completion_code: str | None = None
    redirect_url: str | None = None
    participant_parameter: str = "PROLIFIC_PID"
    experimenter_key: str = field(default_factory=lambda: secrets.token_urlsafe(24), repr=False)

    def public(self) -> dict:
        """What a participant's page may show (the experimenter's key left out)."""
        return {
            "title": self.title, "description": self.description,
            "instructions": self.instructions, "consent": self.consent,
            "completion_code": self.completion_code, "redirect_url": self.redirect_url,
            "participant_parameter": self.participant_parameter,
        }  # fmt: skip


def _read_toml(path: Path) -> dict:
    if sys.version_info >= (3, 11):
        import tomllib
    else:  # pragma: no cover - Python 3.10
        import tomli as tomllib
    try:
        text = path.read_bytes()
    except FileNotFoundError:
        raise ValueError(f"study: no such file: {path}") from None
    except IsADirectoryError:
        raise ValueError(f"study: {path} is a folder, not a study file") from None
    except OSError as error:
        raise ValueError(f"study: cannot read {path} ({error.strerror})") from None
    try:
        return tomllib.loads(text.decode("utf-8"))
    except UnicodeDecodeError:
        raise ValueError(f"study: {path} is not UTF-8 text") from None
    except tomllib.TOMLDecodeError as error:
        raise ValueError(f"study: {path} is not valid TOML ({error})") from None


def load_study(path: str | os.PathLike) -> Study:
    """Read and check a study file.

    Raises:
        ValueError: Naming the file and the key at fault (a missing or unreadable file, bad
            TOML, an unknown key, a value of the wrong kind, settings that do not check).
        TypeError: If ``path`` is not a path.
    """
    if not isinstance(path, (str, os.PathLike)):
        raise TypeError(f"study: expected a path to a TOML file, got {type(path).__name__}")
    path = Path(path)
    document = _read_toml(path)
    unknown = sorted(set(document) - {*_TEXTS, "settings"})
    if unknown:
        raise ValueError(
            f"study: {path}: unknown key(s) {unknown}; expected some of "
            f"{sorted({*_TEXTS, 'settings'})}"
        )
    missing = [key for key in _REQUIRED if key not in document]
    if missing:
        raise ValueError(f"study: {path}: missing {', '.join(missing)}")
    values = {}
    for key in _TEXTS:
        if key in document:
            value = document[key]
            if not isinstance(value, str) or not value.strip() or len(value) > _MAX_TEXT:
                raise ValueError(
                    f"study: {path}: {key}: expected non-empty text of at most {_MAX_TEXT} "
                    f"characters, got {value!r:.80}"
                )
            values[key] = value.strip()
    url = values.get("redirect_url")
    if url is not None and not re.fullmatch(r"https?://[^\s<>\"']+", url):
        raise ValueError(f"study: {path}: redirect_url: expected an http(s) address, got {url!r}")
    name = values.get("participant_parameter")
    if name is not None and not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_.-]{0,63}", name):
        raise ValueError(
            f"study: {path}: participant_parameter: expected a name such as PROLIFIC_PID, "
            f"got {name!r}"
        )
    key = values.get("experimenter_key")
    if key is not None and len(key) < MIN_KEY_LENGTH:
        raise ValueError(
            f"study: {path}: experimenter_key: expected at least {MIN_KEY_LENGTH} characters"
        )
    settings = document["settings"]
    if not isinstance(settings, dict):
        raise ValueError(f"study: {path}: settings: expected a [settings] table")
    for reserved in ("seed", "participant"):
        if reserved in settings:
            raise ValueError(
                f"study: {path}: settings.{reserved}: set per participant, not by the study"
            )
    try:
        checked = check_settings(settings, draw_seed=False)
    except (ValueError, TypeError) as error:
        raise ValueError(f"study: {path}: settings.{error}") from None
    return Study(settings=checked, **values)
