"""The API reference pages, written from each public module's ``__all__``.

Each page documents every name its module exports, in the order of ``__all__``, with the
autodoc directive of its kind; ``tests/test_api_reference.py`` checks that every exported
name has a docstring and a place here.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
from pathlib import Path

MODULES = {
    "rewardlearn": "The package: version and warnings",
    "rewardlearn.envs": "Environments: tabular MDPs, worlds, the Driver task, gymnasium adapters",
    "rewardlearn.planning": "Planning, batched over rewards",
    "rewardlearn.data": "Trajectories, rollouts and demonstration files",
    "rewardlearn.metrics": "Metrics: EVD, policy loss, alignment",
    "rewardlearn.algorithms": "Named methods: imitation, IRL, RLHF, ranked demonstrations",
    "rewardlearn.feedback": "Feedback as reward-rational choice",
    "rewardlearn.inference": "Beliefs and inference",
    "rewardlearn.teachers": "Simulated teachers",
    "rewardlearn.active": "Asking good questions",
    "rewardlearn.teaching": "Teaching and knowing when to stop",
    "rewardlearn.rewards": "Neural reward models and segments",
    "rewardlearn.language": "Language: text rewards and comparative feedback",
    "rewardlearn.humans": "People in the loop: sessions, stores, query kinds",
    "rewardlearn.web": "The browser front end",
    "rewardlearn.sweep": "Sweeps of experiments",
    "rewardlearn.testing": "Conformance checks for extensions",
    "rewardlearn.plotting": "Plots",
    "rewardlearn.exceptions": "Warnings",
}
"""Every documented module, with its page title."""


def data_docstring(module_name: str, name: str, value) -> tuple[str, str] | None:
    """``(defining module, docstring)`` of a constant: the string written after it.

    A constant has no ``__doc__`` of its own (it would be its type's), so the docstring is
    read from the source of whichever module of the package assigns it.
    """
    from sphinx.pycode import ModuleAnalyzer

    package = importlib.import_module(module_name)
    candidates = [module_name] + [
        info.name
        for info in pkgutil.walk_packages(getattr(package, "__path__", []), f"{module_name}.")
    ]
    found = []
    for candidate in candidates:
        try:
            module = importlib.import_module(candidate)
            docs = ModuleAnalyzer.for_module(candidate).find_attr_docs()
        except Exception:  # a module that needs an extra, or has no source
            continue
        for (scope, attribute), lines in docs.items():
            if scope or getattr(module, attribute, None) is not value:
                continue
            if attribute == name:
                return candidate, "\n".join(lines).strip()
            if not isinstance(value, (int, float, str, bytes)):  # renamed on export
                found.append((candidate, "\n".join(lines).strip()))
    return found[0] if found else None


def directive(module_name: str, name: str, value) -> str | None:
    """The autodoc directive for ``module_name.name``, or None for a submodule."""
    target = f"{module_name}.{name}"
    if inspect.ismodule(value):
        return None
    if inspect.isclass(value):
        return f".. autoclass:: {target}\n   :members:\n   :show-inheritance:\n"
    if callable(value):
        return f".. autofunction:: {target}\n"
    found = data_docstring(module_name, name, value)
    doc = "(undocumented)" if found is None else found[1]
    indented = "\n".join(f"   {line}" if line else "" for line in doc.splitlines())
    return f".. py:data:: {target}\n\n{indented}\n"


def public_names(module_name: str) -> list[tuple[str, object]]:
    """``(name, object)`` for each name of the module's ``__all__``."""
    module = importlib.import_module(module_name)
    return [(name, getattr(module, name)) for name in module.__all__]


def page(module_name: str, title: str, seen: dict) -> str:
    """The MyST source of one module's page.

    A class or function that an earlier page documents already (one object exported by two
    modules) gets a line pointing there instead of a second description.
    """
    blocks = []
    for name, value in public_names(module_name):
        if name == "__version__":
            continue
        first = seen.get(id(value)) if (inspect.isclass(value) or callable(value)) else None
        if first is not None:
            blocks.append(f"``{name}`` is :py:obj:`{first}`, documented there.\n")
            continue
        block = directive(module_name, name, value)
        if block:
            seen.setdefault(id(value), f"{module_name}.{name}")
            blocks.append(block)
    body = "\n".join(blocks)
    heading = f"`{module_name}`: {title}"
    return (
        f"# {heading}\n\n"
        f"```{{eval-rst}}\n.. automodule:: {module_name}\n   :no-members:\n\n{body}```\n"
    )


def write_pages(folder: Path) -> list[Path]:
    """Write one page per module and the index of them into ``folder``."""
    folder.mkdir(parents=True, exist_ok=True)
    written, seen = [], {}
    for module_name, title in MODULES.items():
        path = folder / f"{module_name}.md"
        text = page(module_name, title, seen)
        if not path.exists() or path.read_text() != text:  # unchanged pages keep their cache
            path.write_text(text)
        written.append(path)
    toctree = "\n".join(path.stem for path in written)
    index = (
        "# API reference\n\nEvery name each module exports in its `__all__`, with its "
        "docstring: shapes, defaults and the paper it follows.\n\n"
        f"```{{toctree}}\n:maxdepth: 1\n\n{toctree}\n```\n"
    )
    index_path = folder / "index.md"
    if not index_path.exists() or index_path.read_text() != index:
        index_path.write_text(index)
    return written
