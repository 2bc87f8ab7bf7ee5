"""The pages state what the code does: each model's parameter list in docs/models.md and
every number between <!-- number --> markers are what docs/tools/make_docs.py measures now
(``make docs`` rewrites them; this fails when one is stale)."""

import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "docs" / "tools"))

import make_docs  # noqa: E402


def test_no_page_states_a_stale_list_or_number():
    assert make_docs.stale_pages() == []


def test_every_bundled_model_has_its_parameter_list_in_the_model_reference():
    from addon.core import bundled

    text = (ROOT / "docs" / "models.md").read_text()
    listed = set(re.findall(r"<!-- inputs (\w+) -->", text))
    assert listed == {m.id for m in bundled()} | {"common"}


def test_every_marked_number_is_one_make_docs_measures():
    for page in make_docs.pages():
        for name in re.findall(r"<!-- number (\w+) -->", page.read_text()):
            assert name in make_docs.NUMBERS, (page.name, name)


def test_troubleshooting_quotes_what_the_code_says():
    """Every report reason and panel line the page quotes is a string of the code."""
    page = (ROOT / "docs" / "troubleshooting.md").read_text()
    code = "".join(p.read_text() for p in (ROOT / "addon" / "blender").rglob("*.py"))
    quoted = re.findall(r"^- `([^`]+)`", page, re.M)
    assert len(quoted) >= 7
    for text in quoted:
        fixed = re.split(r" N | M ", text)[0]  # 'outside its cone at N of M points'
        assert fixed in code, text
