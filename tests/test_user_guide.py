"""The parameter help and the user guide speak to a user: what a parameter does, not when or in
which numbered part of the project's work it came to be; every link in the guide leads to a file
of the repository."""

import os
import re

import pytest

from core import schema

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# A reference to the project's own history: its work periods, commits, dates, or a machine's
# working folders; in a help string also a numbered part of a page ("docs/performance.md
# section 4"), which moves when the page does.
HISTORY = re.compile(r"\bsess(?:ion|ions)\b|\bcommit [0-9a-f]{7}|\bissue \d|pre-?regist|"
                     r"/(?:work|tmp)/|"
                     r"\b20\d\d-\d\d-\d\d\b", re.IGNORECASE)
SECTION_NUMBER = re.compile(r"\bsections? \d", re.IGNORECASE)
GUIDE = ["README.md", os.path.join("docs", "results", "README.md")] + sorted(
    os.path.join("docs", n) for n in os.listdir(os.path.join(REPO, "docs"))
    if n.endswith(".md") and n != "performance.md")


@pytest.mark.parametrize("name", sorted(schema.PARAMS))
def test_a_parameters_help_names_no_part_of_the_projects_history(name):
    text = schema.PARAMS[name].help
    assert not HISTORY.search(text) and not SECTION_NUMBER.search(text), text


@pytest.mark.parametrize("page", GUIDE + [os.path.join("docs", "performance.md")])
def test_the_guide_names_no_part_of_the_projects_history(page):
    with open(os.path.join(REPO, page)) as f:
        hits = [line.strip() for line in f if HISTORY.search(line)]
    assert not hits


@pytest.mark.parametrize("page", GUIDE + [os.path.join("docs", "performance.md")])
def test_every_relative_link_of_the_guide_leads_to_a_file(page):
    with open(os.path.join(REPO, page)) as f:
        targets = re.findall(r"\]\(([^)#\s]+)", f.read())
    missing = [t for t in targets if "://" not in t
               and not os.path.exists(os.path.join(REPO, os.path.dirname(page), t))]
    assert not missing


# A page's section numbers move when the page does: code cites a page by a section's title.
CITED_SECTION_NUMBER = re.compile(r"\.md,?\s+sections?\s+\d", re.IGNORECASE)


def test_no_python_file_cites_a_page_by_section_number():
    hits = []
    for top, dirs, files in os.walk(REPO):
        dirs[:] = [d for d in dirs if not d.startswith(".")]  # .git, .venv
        for name in files:
            if name.endswith(".py"):
                path = os.path.join(top, name)
                with open(path, encoding="utf-8") as f:
                    if CITED_SECTION_NUMBER.search(f.read()):
                        hits.append(os.path.relpath(path, REPO))
    assert not hits
