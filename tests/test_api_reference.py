"""Every public name is in the API reference, with a docstring of its own."""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import sys
from pathlib import Path

import pytest

import rewardlearn

DOCS = Path(__file__).resolve().parents[1] / "docs"
sys.path.insert(0, str(DOCS))
api_pages = importlib.import_module("api_pages")
NOT_API = {"rewardlearn.cli"}  # the command line, documented by its --help and the guide


def own_docstring(value) -> str:
    """The docstring written for ``value`` itself, not one inherited from a base class."""
    if inspect.isclass(value):
        return value.__dict__.get("__doc__") or ""
    return getattr(value, "__doc__", None) or ""


@pytest.mark.parametrize("module_name", sorted(api_pages.MODULES))
def test_every_exported_name_has_a_docstring(module_name):
    missing = []
    for name, value in api_pages.public_names(module_name):
        if name == "__version__" or inspect.ismodule(value):
            continue
        if inspect.isclass(value) or callable(value):
            if not own_docstring(value).strip():
                missing.append(name)
        elif api_pages.data_docstring(module_name, name, value) is None:
            missing.append(f"{name} (a constant: write a docstring after its assignment)")
    assert not missing, f"{module_name} exports names without a docstring: {missing}"


def test_every_module_with_an_all_has_a_page():
    modules = {"rewardlearn"} | {
        info.name
        for info in pkgutil.iter_modules(rewardlearn.__path__, "rewardlearn.")
        if not info.name.rsplit(".", 1)[1].startswith("_")
    }
    with_all = {name for name in modules if hasattr(importlib.import_module(name), "__all__")}
    missing = sorted(with_all - NOT_API - set(api_pages.MODULES))
    assert not missing, f"add these modules to docs/api_pages.MODULES: {missing}"


def test_each_page_names_every_export(tmp_path):
    api_pages.write_pages(tmp_path)
    for module_name in api_pages.MODULES:
        text = (tmp_path / f"{module_name}.md").read_text()
        for name, value in api_pages.public_names(module_name):
            if name == "__version__" or inspect.ismodule(value):
                continue
            assert f"{module_name}.{name}" in text or f"``{name}`` is" in text, (
                f"{module_name}.{name} is missing from its API page"
            )
