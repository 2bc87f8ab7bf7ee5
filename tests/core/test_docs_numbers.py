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
