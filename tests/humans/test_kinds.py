"""Query kinds for people as plugins: the registry, each kind's page module, new kinds."""

import dataclasses
import re
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

from rewardlearn.feedback import Choice, Rating
from rewardlearn.humans import SessionManager
from rewardlearn.humans.domains import QUERY_KINDS, make_domain
from rewardlearn.humans.kinds import KINDS, QueryKind, get_kind, kind_names, offered, register
from rewardlearn.humans.kinds.choice import ChoiceKind
from rewardlearn.humans.kinds.language import language_extra_missing
from rewardlearn.humans.kinds.rating import CUTPOINTS, LEVELS
from rewardlearn.humans.settings import (
    DEFAULT_SETTINGS,
    SessionSettings,
    check_settings,
    query_kinds,
)
from rewardlearn.humans.terminal import HELP, parse, render

STATIC = Path(str(resources.files("rewardlearn.web") / "static"))


def test_the_shipped_kinds_are_registered_in_order_and_offered_where_they_can_be_shown():
    assert kind_names() == QUERY_KINDS == (
        "comparison", "choice", "ranking", "rating", "critique", "estop", "demonstration",
        "language",
    )  # fmt: skip
    assert kind_names(many_options=True) == ("choice", "ranking")
    language = () if language_extra_missing() else ("language",)  # needs the language extra
    assert offered(make_domain("driver")) == ("comparison", "choice", "ranking", "rating",
                                              *language)  # fmt: skip
    assert make_domain("gridworld").query_kinds == QUERY_KINDS[:-1]
    assert dict(HELP) == {name: kind.help for name, kind in KINDS.items()}


@pytest.mark.parametrize("name", list(KINDS))
def test_every_kind_has_a_page_module_with_its_prompt_hint_and_renderer(name):
    source = (STATIC / "kinds" / f"{name}.js").read_text()
    for export in ("export const prompt", "export const hint", "export function render("):
        assert export in source, (name, export)
    assert re.search(r'from "\.\./draw\.js"', source)


def test_unknown_and_duplicate_kinds_are_refused_by_name():
    with pytest.raises(ValueError, match="kind: expected one of comparison"):
        get_kind("gesture")
    with pytest.raises(ValueError, match="kind: expected one of"):
        get_kind(3)
    with pytest.raises(ValueError, match="kind: name 'choice'"):
        register(ChoiceKind())
    with pytest.raises(TypeError, match="kind: expected a QueryKind"):
        register("choice")


def test_settings_are_a_frozen_checked_dataclass_stored_as_the_same_dict():
    stored = check_settings({"env": "gridworld", "query": "estop", "seed": 4})
    settings = SessionSettings.from_dict(stored, draw_seed=False)
    assert settings.to_dict() == stored and list(settings.to_dict()) == list(stored)
    assert list(stored) == [*DEFAULT_SETTINGS, "seed"] and stored["beta"] == 5.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        settings.queries = 3
    assert settings.replace(queries=3).queries == 3
    assert "seed" not in check_settings({}, draw_seed=False)
    with pytest.raises(ValueError, match="queries: expected an integer >= 1"):
        settings.replace(queries=0)
    with pytest.raises(TypeError, match="settings: expected a dict"):
        SessionSettings.from_dict([("env", "driver")])
    with pytest.raises(ValueError, match="query: the driver domain offers"):
        check_settings({"query": "critique"})
    with pytest.raises(ValueError, match="queries: the pool of choice queries holds"):
        check_settings({"query": "choice", "queries": 10_000})


class BestOfTwo(ChoiceKind):
    """A kind written outside the package: the better of two, with no tie."""

    name = "best_of_two"
    many_options = False
    question = "Which of the two is better?"

    def pool_members(self, n, pool_seed, options):
        return np.stack(np.triu_indices(n, k=1), axis=1)


@pytest.fixture
def best_of_two():
    kind = register(BestOfTwo())
    yield kind
    del KINDS[kind.name]


def test_a_new_kind_is_asked_answered_typed_and_exported_with_no_other_change(
    best_of_two, tmp_path
):
    assert isinstance(best_of_two, QueryKind)
    assert make_domain("driver").query_kinds[-1] == "best_of_two"
    manager = SessionManager(tmp_path / "s.db", {"queries": 3})
    token = manager.create(query="best_of_two", seed=1)
    state = manager.state(token)
    domain = manager.domain(token)
    assert state["query"]["kind"] == "best_of_two" and len(state["query"]["options"]) == 2
    assert "Which of the two is better?" in render(state, domain)
    state = manager.answer(token, state["query"]["id"], parse("2", state["query"], domain))
    state = manager.answer(token, state["query"]["id"], {"skip": True})
    (item,) = manager.feedback(token)
    assert type(item) is Choice and item.chosen.tolist() == [1]
    assert '"query": "best_of_two"' in manager.export(token)


def test_a_rating_is_typed_checked_and_becomes_an_ordered_logit_rating(tmp_path):
    manager = SessionManager(tmp_path / "s.db", {"queries": 3})
    token = manager.create(query="rating", seed=2)
    state = manager.state(token)
    domain = manager.domain(token)
    query = state["query"]
    assert query["kind"] == "rating" and len(query["options"]) == 1 and query["levels"] == 5
    assert "from 1 (worst) to 5 (best)" in render(state, domain)
    for bad in ("0", "6", "2 3", "good"):
        with pytest.raises(ValueError):
            parse(bad, query, domain)
    with pytest.raises(ValueError, match=r"answer\.rating: expected an integer from 1 to 5"):
        manager.answer(token, query["id"], {"rating": 2.0})
    state = manager.answer(token, query["id"], parse("4", query, domain))
    assert state["query"]["options"] != query["options"]  # a trajectory is rated once
    state = manager.answer(token, state["query"]["id"], parse("1", state["query"], domain))
    items = manager.feedback(token)
    assert [type(item) for item in items] == [Rating, Rating]
    assert [item.chosen.tolist() for item in items] == [[3], [0]]
    for item in items:
        assert item.n_levels == LEVELS and item.cutpoints.tolist() == CUTPOINTS.tolist()
        assert item.beta == make_domain("driver").default_beta


def test_a_kind_that_forgets_a_piece_cannot_be_built():
    class WithoutFeedback(QueryKind):
        name = "half"

        def next_record(self, settings, belief, domain, rng, used):
            return {"kind": self.name}

        def display(self, domain, record):
            return record

        def normalise(self, domain, record, answer):
            return answer

        def render(self, query, domain):
            return []

        def parse(self, text, query, domain):
            return {}

    with pytest.raises(TypeError, match="feedback"):
        WithoutFeedback()


def test_a_rating_session_asks_by_its_own_acquisition_and_refuses_one_that_cannot_score_it(
    tmp_path,
):
    from rewardlearn.active import ACQUISITIONS
    from rewardlearn.humans.pools import pool, spread_subset

    first = {}
    for acquisition in ("mutual_information", "disagreement", "max_entropy"):
        manager = SessionManager(tmp_path / f"{acquisition}.db", {"queries": 3})
        token = manager.create(query="rating", acquisition=acquisition, seed=4)
        settings = SessionSettings.from_dict(
            {"queries": 3, "query": "rating", "acquisition": acquisition, "seed": 4}
        )
        belief = manager.belief(token)
        candidates = pool(settings.env, settings.pool_seed, "rating", settings.options,
                          settings.beta, settings.tie)  # fmt: skip
        samples = spread_subset(belief.samples, settings.scoring_samples)
        expected = np.argmax(ACQUISITIONS[acquisition](candidates, samples, rng=0))
        manager.state(token)
        first[acquisition] = manager.store.queries(token)[0][1]["pool_index"]
        assert first[acquisition] == expected, acquisition
    for acquisition in ("regret", "volume_removal_rss17"):
        with pytest.raises(ValueError, match=rf"acquisition: {acquisition} cannot choose "
                           r"'rating' queries \(query: .*Rating query has no options"):  # fmt: skip
            SessionManager(tmp_path / "refused.db").create(query="rating", acquisition=acquisition)
    assert len(set(first.values())) > 1  # the acquisitions disagree, so each was used
    assert "rating" not in query_kinds("driver", "regret")
    assert "rating" in query_kinds("driver", "disagreement")
