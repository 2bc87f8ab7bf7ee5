"""pass_report: what the software pass says it did, object by object."""

import pytest

pytest.importorskip("bpy")

from addon.blender.backends.pass_report import ObjectReport, ShadeReport, report_copy  # noqa: E402


def test_a_report_sorts_its_objects_by_status_and_finds_them_by_name():
    report = ShadeReport(objects=[ObjectReport("A", "done"), ObjectReport("B", "cached"),
                                  ObjectReport("C", "skipped", reason="not a mesh")])
    assert [o.name for o in report.done] == ["A"]
    assert [o.name for o in report.cached] == ["B"]
    assert [o.name for o in report.skipped] == ["C"]
    assert report["C"].reason == "not a mesh" and report.ok
    with pytest.raises(KeyError, match="no object 'D' in this report"):
        report["D"]


def test_an_error_makes_the_report_not_ok_and_is_printed_first():
    report = ShadeReport(errors=["unknown model 'x'"], warnings=["no lights"])
    assert not report.ok
    lines = str(report).splitlines()
    assert lines[0].startswith("Shading Models: 0 shaded, 0 unchanged, 0 skipped in ")
    assert lines[1:] == ["error: unknown model 'x'", "warning: no lights"]


def test_a_copy_has_the_changes_no_timings_and_lists_of_its_own():
    first = ObjectReport("A", "done", seconds=0.5, timings={"read": 0.1},
                         notes=["n"], lights_used=["Sun"], lights_skipped=[("Spot", "far")])
    copy = report_copy(first, status="cached")
    assert (copy.name, copy.status, copy.seconds, copy.timings) == ("A", "cached", 0.5, {})
    copy.notes.append("more")
    copy.lights_used.clear()
    copy.lights_skipped.append(("Point", "hidden"))
    assert (first.notes, first.lights_used, first.lights_skipped) == \
        (["n"], ["Sun"], [("Spot", "far")])
    assert first.status == "done" and first.timings == {"read": 0.1}
