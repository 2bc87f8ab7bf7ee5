"""render --output: the pattern's tokens checked once, and each output's path. A bad
pattern is a ``PatternError`` whose text is the command line's one line (jobs raises it as
its CliError)."""

from __future__ import annotations

import re
import string
from pathlib import Path


class PatternError(ValueError):
    """A --output pattern the command line refuses; the message names it and says why."""


OUTPUT_TOKENS = ("model", "frequency", "engine", "frame")
#: A plain format spec: fill/align and a width of at most two digits ({frame:04d}, {model:>8}).
_PLAIN_SPEC = re.compile(r"(?:.?[<>^])?0?\d{0,2}d?")
#: Up to this many outputs the pattern's names are all made and compared; beyond it the
#: pattern must hold each token that varies (a set of millions of paths is gigabytes).
NAMES_CHECKED = 100_000


def check_tokens(pattern: str) -> set:
    """Only the documented tokens, no attribute or index access, plain specs only; the
    tokens the pattern holds ('frame' also for #)."""
    usage = ("(tokens: {model}, {frequency}, {engine}, {frame} with a plain width "
             "such as {frame:04d}, or # for the frame)")
    try:
        fields = list(string.Formatter().parse(pattern))
    except ValueError as exc:
        raise PatternError(f"--output {pattern!r}: {exc} {usage}") from None
    held = {"frame"} if "#" in pattern else set()
    for _, name, spec, conversion in fields:
        if name is None:
            continue
        if name not in OUTPUT_TOKENS or conversion or not _PLAIN_SPEC.fullmatch(spec or ""):
            shown = "{" + name + (f"!{conversion}" if conversion else "") + \
                    (f":{spec}" if spec else "") + "}"
            raise PatternError(f"--output {pattern!r}: {shown} is not allowed {usage}")
        if spec and spec.endswith("d") and name != "frame":
            raise PatternError(f"--output {pattern!r}: {{{name}:{spec}}} is not a number {usage}")
        held.add(name)
    return held


def output_path(pattern: str, **tokens) -> Path:
    """One output's path; ``pattern`` was checked once by ``check_tokens``."""
    frame = tokens["frame"]
    text = re.sub(r"#+", lambda m: f"{frame:0{len(m.group())}d}", pattern)
    return Path(text.format(**tokens))


def check_pattern(pattern, held, models, frequencies, frames, engine) -> str:
    """The pattern's suffix, once its names for every model, frequency and frame are
    distinct and each part fits a file system (255 bytes)."""
    suffix = Path(pattern).suffix.lower()
    if suffix not in (".png", ".exr"):
        raise PatternError(f"--output {pattern!r}: the file name must end in .png or .exr")
    clash = (f"--output {pattern!r}: several renders would share a file name; put "
             "{model}, {frequency} and # (the frame) in the pattern")
    count = len(models) * len(frequencies) * len(frames)
    if count > NAMES_CHECKED:
        varying = {"model": len(models), "frequency": len(frequencies), "frame": len(frames)}
        if any(n > 1 and token not in held for token, n in varying.items()):
            raise PatternError(clash)
        frames = (frames[0], frames[-1])  # the models' and frequencies' names at two frames
    names = {output_path(pattern, model=m, frequency=f, engine=engine, frame=t)
             for m in models for f in frequencies for t in frames}
    if len(names) < len(models) * len(frequencies) * len(frames):
        raise PatternError(clash)
    if any(len(part.encode("utf-8", "surrogateescape")) > 255 for p in names
           for part in p.parts):
        raise PatternError(f"--output {pattern!r}: a file or folder name longer than 255 bytes")
    return suffix
