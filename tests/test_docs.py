"""The documentation's sources: every example runs at build time under a name of its own."""

from pathlib import Path

DOCS = Path(__file__).resolve().parents[1] / "docs"
PAGES = sorted(p for p in DOCS.rglob("*.md") if "_build" not in p.parts and "api" not in p.parts)


def test_the_guide_has_a_page_per_family_each_with_an_executed_example():
    families = ["planning", "demonstrations", "feedback", "inference", "active", "teaching",
                "deep", "suboptimal", "language", "people", "sweeps"]  # fmt: skip
    index = (DOCS / "guide" / "index.md").read_text()
    for family in families:
        page = DOCS / "guide" / f"{family}.md"
        assert page.exists() and family in index, family
        assert ".. plot::" in page.read_text(), f"{family}: no example runs when the site builds"


def test_python_examples_run_when_the_site_builds():
    # a ```python fence would be shown without running; examples are plot blocks
    for page in PAGES:
        assert "```python" not in page.read_text(), f"{page.name}: a Python example that never runs"


def test_every_inline_plot_block_has_a_file_name_of_its_own():
    # each eval-rst block restarts the plot directive's counter: unnamed blocks of one page
    # would all write <page>-1.png, and only the last one would be shown (or fail the build)
    names = []
    for page in PAGES:
        lines = page.read_text().splitlines()
        for i, line in enumerate(lines):
            if line.strip() != ".. plot::":  # ".. plot:: file.py" is named by its file
                continue
            options = []
            for following in lines[i + 1 :]:
                if not following.strip().startswith(":"):
                    break
                options.append(following.strip())
            prefixes = [o.split(None, 1)[1] for o in options if o.startswith(":filename-prefix:")]
            assert prefixes, f"{page.relative_to(DOCS)}:{i + 1}: a plot block without a name"
            names.append(prefixes[0])
    assert names and len(names) == len(set(names)), "two plot blocks share a :filename-prefix:"
