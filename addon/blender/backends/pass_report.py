"""What the software pass says it did: one ``ObjectReport`` per object, the pass's
``ShadeReport``, and ``Skip``, the exception that turns a problem into a report line."""

from __future__ import annotations

from dataclasses import dataclass, field

@dataclass
class ObjectReport:
    """What the pass did with one object.

    status: 'done' (computed and written), 'cached' (unchanged since the last pass, not
    recomputed), or 'skipped' (nothing changed; ``reason`` says why).
    """

    name: str
    status: str
    reason: str = ""
    model: str = ""
    frequency: str = ""
    attribute: str = ""
    domain: str = ""
    count: int = 0  # colors written (points, corners)
    shadow_rays: int = 0  # points x casting lights (points facing away then skip theirs)
    points: int = 0  # points shaded (vertices, corners or faces)
    seconds: float = 0.0
    timings: dict = field(default_factory=dict)  # step -> seconds
    operations: int = 0  # array operations per point left after folding
    bad: int = 0  # points made black (non-finite or zero normal)
    batch: int = 0  # objects shaded together in the same core call (this one included)
    space: str = ""  # 'world', or 'object': shaded in its own space (see OWN_SPACE_POINTS)
    lights_used: list = field(default_factory=list)
    lights_skipped: list = field(default_factory=list)  # (light, reason)
    notes: list = field(default_factory=list)

    def line(self) -> str:
        text = f"{self.name}: {self.status}"
        if self.status == "skipped":
            return f"{text} ({self.reason})"
        text += (f", {self.model} {self.frequency} -> {self.attribute} ({self.domain}, "
                 f"{self.count} colors) in {self.seconds * 1e3:.2f} ms")
        if self.reason:
            text += f" ({self.reason})"
        if self.bad:
            text += f"; {self.bad} points black (non-finite values or a zero normal)"
        for light, why in self.lights_skipped:
            text += f"; light {light} skipped: {why}"
        for note in self.notes:
            text += f"; {note}"
        return text


@dataclass
class ShadeReport:
    """The pass over a list of objects: one ObjectReport each, plus scene-wide messages.

    errors: input that stopped the whole pass (unknown model, bad parameter): nothing was
    changed. warnings: things the user should know (no lights, no camera).
    """

    objects: list = field(default_factory=list)
    errors: list = field(default_factory=list)
    warnings: list = field(default_factory=list)
    seconds: float = 0.0
    timings: dict = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return not self.errors

    def _with(self, status):
        return [o for o in self.objects if o.status == status]

    @property
    def done(self):
        return self._with("done")

    @property
    def cached(self):
        return self._with("cached")

    @property
    def skipped(self):
        return self._with("skipped")

    def __getitem__(self, name: str) -> ObjectReport:
        for entry in self.objects:
            if entry.name == name:
                return entry
        raise KeyError(f"no object '{name}' in this report")

    def __str__(self) -> str:
        lines = [f"Shading Models: {len(self.done)} shaded, {len(self.cached)} unchanged, "
                 f"{len(self.skipped)} skipped in {self.seconds * 1e3:.1f} ms"]
        lines += [f"error: {e}" for e in self.errors]
        lines += [f"warning: {w}" for w in self.warnings]
        lines += ["  " + o.line() for o in self.objects]
        return "\n".join(lines)


class Skip(Exception):
    """An object the pass cannot shade; the message is the reason given in the report."""


def report_copy(report: ObjectReport, **changes) -> ObjectReport:
    """A copy of ``report`` with ``changes`` and no timings, its lists copied too (each
    report is its caller's): 0.6 us, where dataclasses.replace takes 3 and __dict__.update
    and list() after 1.1."""
    fields = report.__dict__.copy()
    fields["notes"], fields["lights_used"] = list(report.notes), list(report.lights_used)
    fields["lights_skipped"], fields["timings"] = list(report.lights_skipped), {}
    fields.update(changes)
    result = object.__new__(ObjectReport)
    result.__dict__ = fields
    return result
