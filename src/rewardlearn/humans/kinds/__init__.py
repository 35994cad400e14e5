"""Query kinds for people as plugins: one module per kind, registered where it is defined.

To add a kind, write a :class:`QueryKind` subclass in a module of this package, register an
instance, import the module below, and write ``web/static/kinds/{name}.js`` for the page.
The session manager, answers, settings, the terminal and the page find it by name.
"""

import importlib

from rewardlearn.humans.kinds.base import *  # noqa: F403  (the kinds' base, re-exported)
from rewardlearn.humans.kinds.base import KINDS
from rewardlearn.humans.kinds.base import __all__ as _base_all

_BUILT_IN = (
    "comparison", "choice", "ranking", "rating", "critique", "estop", "demonstration",
    "language",
)  # fmt: skip
"""The kinds shipped, imported (and so registered) in this order."""
for _name in _BUILT_IN:
    importlib.import_module(f"rewardlearn.humans.kinds.{_name}")

__all__ = [*_base_all, "kind_names", "offered"]


def kind_names(*, many_options: bool | None = None) -> tuple[str, ...]:
    """Names of the registered kinds, in the order registered.

    Args:
        many_options: If given, only the kinds whose ``many_options`` is this.
    """
    return tuple(name for name, kind in KINDS.items()
                 if many_options is None or kind.many_options == many_options)  # fmt: skip


def offered(domain) -> tuple[str, ...]:
    """Names of the kinds ``domain`` can show, in the order registered."""
    return tuple(name for name, kind in KINDS.items() if kind.offered_in(domain))
