"""Memory estimates and the budget: the formulas hand-computed, where the available memory
is read from, and the refusal's message."""

import io

import pytest

from addon.core import budget

MB = 1024 ** 2


def test_a_render_costs_its_base_pixels_cells_and_corners():
    assert budget.render_bytes(100, 50) == 320 * MB + 5000 * 250
    assert budget.render_bytes(100, 50, cells=2, corners=10) == \
        320 * MB + 5000 * (250 + 2 * 40) + 10 * 512


def test_a_subdivision_costs_four_times_the_faces_per_level():
    assert budget.subdivision_bytes(6, 0) == 320 * MB + 6 * 1600
    assert budget.subdivision_bytes(6, 2, corners=8) == 320 * MB + 6 * 16 * 1600 + 8 * 512


def test_the_budget_is_what_is_asked_for_or_half_of_what_is_available(monkeypatch):
    assert budget.budget_bytes(2.5) == 2_684_354_560
    monkeypatch.setattr(budget, "available_bytes", lambda: 1001)
    assert budget.budget_bytes() == 500


def test_available_memory_is_memavailable_then_the_physical_memory(monkeypatch):
    meminfo = "MemTotal:  999999 kB\nMemAvailable:    2048 kB\n"
    monkeypatch.setattr(budget, "open", lambda path: io.StringIO(meminfo), raising=False)
    assert budget.available_bytes() == 2048 * 1024

    def no_proc(path):
        raise OSError("no /proc here")
    monkeypatch.setattr(budget, "open", no_proc, raising=False)
    pages = {"SC_PAGE_SIZE": 4096, "SC_PHYS_PAGES": 1000}
    monkeypatch.setattr(budget.os, "sysconf", lambda name: pages[name])
    assert budget.available_bytes() == 4_096_000

    def no_sysconf(name):
        raise ValueError(name)
    monkeypatch.setattr(budget.os, "sysconf", no_sysconf)
    assert budget.available_bytes() == 8 * 1024 ** 3


def test_over_budget_is_refused_with_both_numbers():
    budget.check(1024 ** 3, 1024 ** 3, "render", "--max-memory")  # equal: fits
    with pytest.raises(budget.OverBudget) as error:
        budget.check(3 * 1024 ** 3 // 2, 1024 ** 3, "render 1920 x 1080", "raise --max-memory")
    assert str(error.value) == ("render 1920 x 1080 needs about 1.5 GB of memory, more than "
                                "the budget of 1.0 GB (raise --max-memory)")
    assert isinstance(error.value, ValueError)
