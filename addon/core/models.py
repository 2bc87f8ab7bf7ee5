"""Shading models as data: load ``nodegroups/*.toml`` into typed-IR :class:`Model` objects.

A model file is data from a user, not code. Its formula text is parsed by ``ir`` (never
executed), may read only its declared inputs and the built-ins below, and a broken file
raises :class:`ModelError` naming the file, the line and what is wrong; ``load_models``
collects such errors and still loads every other model.

Built-ins a model's ``per_light`` formula reads (computed by ``lighting.PRELUDE``):
    N  unit surface normal            V  unit vector towards the viewer
    L  unit vector towards the light  E  the light's irradiance on a surface facing it
    P  surface position (world)       r  distance to the light (1 for a sun)
The ``ambient`` expression reads the inputs and N, V, P. The result of ``per_light`` is the
name ``radiance`` (a color): one light's contribution. Lights are summed; ambient is
added once.

An optional ``result`` formula says how the lights' sums become the point's colour when
that is not simply their sum plus ambient (Blender Internal's Result ramps act once, on the
summed diffuse and specular): it reads ``sum_<name>`` (any name per_light assigns, summed
over the lights), ``ambient_light`` (the ambient expression's value), the inputs and N, V,
P, and assigns ``radiance``. Without it, radiance = sum_radiance + ambient_light. The numpy
pass reads it, and the node backends (``node_plans.summed_terms``: their light groups give
the terms it sums, and a group of its own computes it).
"""

from __future__ import annotations

import dataclasses
import os
import re
import stat
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from . import ir, lighting, model_checks
from .inputs import Input

AMBIENT_BUILTINS = ("N", "V", "P")
BUNDLED_MODELS = Path(__file__).resolve().parents[2] / "nodegroups"

# Limits on a model file (docs/extending.md, "Limits"), checked before the expensive work:
# the size before the file is read, names before anything is registered in Blender
# (``model_checks``: names, texts, input tables), the formula's size and nesting
# (ir.MAX_FORMULA_NODES, ir.MAX_NESTING) before IR is built.
MAX_FILE_BYTES = 256 * 1024  # the largest bundled model is under 5 KB


class ModelError(ValueError):
    """A model file that cannot be loaded: ``path``, 1-based ``line`` (or None), message."""

    def __init__(self, path, message: str, line: int | None = None):
        self.path, self.message, self.line = str(path), message, line
        super().__init__(f"{self.path}{f':{line}' if line else ''}: {message}")


@dataclass
class Model:
    """A loaded shading model. ``radiance`` and ``ambient`` are typed-IR color expressions."""

    id: str
    name: str
    inputs: dict[str, Input]
    radiance: ir.Expr
    ambient: ir.Expr
    terms: ir.Formula  # the named intermediate terms of per_light, in order
    path: str = ""
    year: int | None = None
    summary: str = ""
    source: str = ""
    notes: str = ""
    #: Terms a ray tracer weighs (Whitted, Hall): key -> Expr of reflection, transmission,
    #: ior, filter; the node backend wires them into Cycles' BSDFs, the numpy pass ignores them.
    traced: dict = field(default_factory=dict)
    traced_terms: ir.Formula | None = None  # the named terms those expressions use
    #: The ``result`` formula's radiance (None: the lights' sum plus ambient) and its terms.
    result: ir.Expr | None = None
    result_terms: ir.Formula | None = None
    #: The file's text as parsed: the node groups label their terms with its lines and
    #: version themselves by its hash, without reading the file again.
    text: str = field(default="", repr=False, compare=False)
    _used: dict = field(default_factory=dict, repr=False, compare=False)

    def resolve(self, params: dict | None = None) -> dict:
        """Defaults filled in and every value validated. Unknown names raise ValueError."""
        params = dict(params or {})
        unknown = sorted(set(params) - set(self.inputs))
        if unknown:
            raise ValueError(f"model '{self.id}' has no parameter {', '.join(map(repr, unknown))}"
                             f" (parameters: {', '.join(self.inputs)})")
        return {name: spec.validate(params.get(name, spec.default))
                for name, spec in self.inputs.items()}

    def used_inputs(self, choices: dict) -> frozenset:
        """The inputs the shading reads when the choice (enum) inputs have the values in
        ``choices`` (name -> choice; missing ones take their defaults): the formula is folded
        with those choices and what it still reads is what a panel shows, so a parameter of
        a shader that is not chosen (or a falloff coefficient of another falloff) is hidden
        with no list to keep in step. The choice inputs themselves are always used."""
        enums = {n: s for n, s in self.inputs.items() if s.type == "enum"}
        key = tuple(choices.get(n, s.default) for n, s in enums.items())
        used = self._used.get(key)
        if used is None:
            constants = {n: ir.const(s.binding(s.validate(v)))
                         for (n, s), v in zip(enums.items(), key)}
            roots = [self.radiance, self.ambient, *self.traced.values(),
                     *([self.result] if self.result is not None else [])]
            read = ir.inputs_of(ir.replace_inputs(roots, constants))
            used = self._used[key] = frozenset(
                n for n in self.inputs if n in read or n in enums)
        return used

    def bindings(self, resolved: dict) -> dict:
        """IR input name -> constant, for the numpy backend."""
        return {name: self.inputs[name].binding(value) for name, value in resolved.items()}


def _line_of(text: str, pattern: str) -> int | None:
    match = re.search(pattern, text, re.MULTILINE)
    return text.count("\n", 0, match.start()) + 1 if match else None


def _parse_input(path, text: str, name: str, table) -> Input:
    """``model_checks.input_from_table``, its ValueError a ModelError on the table's line."""
    try:
        return model_checks.input_from_table(name, table)
    except ValueError as exc:
        line = _line_of(text, rf"^[ \t]*\[inputs\.{re.escape(name)}\]")
        raise ModelError(path, f"input '{name[:model_checks.MAX_NAME_LENGTH]}': {exc}",
                         line) from None


def _parse_section(path, text, scope, enums, section: str, source: str):
    """(terms, parser) of one formula section's ``source``; a formula error is the model
    file's ModelError, on the file's own line."""
    parser = ir.FormulaParser(scope, enums, source=str(path),
                              line_offset=_formula_line(text, section))
    try:
        return parser.parse(source), parser
    except ir.FormulaError as exc:
        raise ModelError(path, exc.message, exc.line) from None


def _formula_line(text: str, key: str) -> int:
    """Line of the first formula line under ``key = '''`` (so ast line 1 maps onto it)."""
    line = _line_of(text, rf"^[ \t]*{key}\s*=") or 1
    opening = text.splitlines()[line - 1].split("=", 1)[1].strip()
    multiline = opening in ("'''", '"""')  # text starts on the next line
    return line if multiline else line - 1


def parse_model(text: str, path="<model>") -> Model:
    """Parse one model file's text. Raises ModelError with the file and line."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        match = re.search(r"line (\d+)", str(exc))
        raise ModelError(path, f"not valid TOML: {exc}", int(match[1]) if match else None) from None

    for key in ("id", "name"):
        if not isinstance(data.get(key), str) or not data[key]:
            raise ModelError(path, f"needs a '{key}' (a string)")
    for key, check in (("id", model_checks.check_name),
                       *((k, model_checks.checked_text) for k in model_checks.TEXT_KEYS),
                       ("year", model_checks.check_year)):
        if key in data:
            try:
                check(data[key], key)
            except ValueError as exc:
                raise ModelError(path, str(exc), _line_of(text, rf"^[ \t]*{key}\s*=")) from None
    formula = data.get("formula")
    if not isinstance(formula, dict) or not isinstance(formula.get("per_light"), str):
        raise ModelError(path, "needs [formula] with per_light = '''...''' text")

    raw_inputs = data.get("inputs", {})
    inputs = {name: _parse_input(path, text, name, table) for name, table in raw_inputs.items()}
    for name, spec in lighting.COMMON_INPUTS.items():
        inputs.setdefault(name, spec)
    for name, spec in inputs.items():  # see without_colorbands: the switch folds a band away
        switch = inputs.get("use_" + name)
        if spec.type == "colorband" and (switch is None or switch.type != "bool"):
            raise ModelError(path, f"input '{name}': a colour band needs a bool input "
                                   f"'use_{name}' that switches it on",
                             _line_of(text, rf"^[ \t]*\[inputs\.{re.escape(name)}\]"))
    input_exprs = {name: ir.inp(name, spec.ir_type) for name, spec in inputs.items()}
    enums = {name: list(spec.choices) for name, spec in inputs.items() if spec.type == "enum"}

    scope = {**input_exprs,
             **{b: lighting.builtin(b) for b in model_checks.PER_LIGHT_BUILTINS}}
    terms, _ = _parse_section(path, text, scope, enums, "per_light", formula["per_light"])
    if "radiance" not in terms.names:
        raise ModelError(path, "per_light must assign 'radiance' (one light's color)",
                         _line_of(text, r"^[ \t]*per_light\s*="))
    radiance = terms["radiance"]
    if radiance.type != ir.COLOR:
        raise ModelError(path, f"'radiance' must be a color, not a {radiance.type}",
                         terms.lines["radiance"])

    ambient_line = _line_of(text, r"^[ \t]*ambient\s*=")
    ambient = ir.const((0.0, 0.0, 0.0), ir.COLOR)
    if "ambient" in formula:
        ambient_scope = {**input_exprs, **{b: lighting.builtin(b) for b in AMBIENT_BUILTINS}}
        try:
            ambient = ir.FormulaParser(ambient_scope, enums, source=str(path),
                                       line_offset=ambient_line or 0
                                       ).parse_expression(str(formula["ambient"]))
        except ir.FormulaError as exc:
            raise ModelError(path, exc.message, ambient_line) from None
    if ambient.type == ir.SCALAR:
        ambient = ir.make("mul", ir.const((1.0, 1.0, 1.0), ir.COLOR), ambient)
    if ambient.type != ir.COLOR:
        raise ModelError(path, f"ambient must be a color, not a {ambient.type}", ambient_line)

    traced, traced_terms = _parse_traced(path, text, formula, input_exprs, enums)
    result, result_terms = _parse_result(path, text, formula, terms, input_exprs, enums)

    known = {"id", "name", "year", "summary", "source", "notes", "inputs", "formula"}
    extra = sorted(set(data) - known)
    if extra:
        raise ModelError(path, f"unknown key {', '.join(extra)} (keys: {', '.join(sorted(known))})")
    return Model(id=data["id"], name=data["name"], inputs=inputs, radiance=radiance,
                 ambient=ambient, terms=terms, path=str(path), year=data.get("year"),
                 summary=str(data.get("summary", "")), source=str(data.get("source", "")),
                 notes=str(data.get("notes", "")), traced=traced, traced_terms=traced_terms,
                 result=result, result_terms=result_terms, text=text)


def summed_input(name: str) -> str:
    """The name the ``result`` formula reads a per_light term's sum over the lights by."""
    return f"sum_{name}"


AMBIENT_LIGHT = "ambient_light"  # the name ``result`` reads the ambient expression by


def _parse_result(path, text: str, formula: dict, terms: ir.Formula, input_exprs: dict,
                  enums: dict):
    """The optional ``result`` formula (see the module docstring): (radiance Expr, its
    Formula), or (None, None). Raises ModelError with the line."""
    if "result" not in formula:
        return None, None
    line = _line_of(text, r"^[ \t]*result\s*=")
    if not isinstance(formula["result"], str):
        raise ModelError(path, "result must be formula text", line)
    scope = {**input_exprs, **{b: lighting.builtin(b) for b in AMBIENT_BUILTINS},
             **{summed_input(n): ir.inp(summed_input(n), e.type) for n, e in terms.names.items()},
             AMBIENT_LIGHT: ir.inp(AMBIENT_LIGHT, ir.COLOR)}
    parsed, _ = _parse_section(path, text, scope, enums, "result", formula["result"])
    radiance = parsed.names.get("radiance")
    if radiance is None or radiance.type != ir.COLOR:
        raise ModelError(path, "result must assign 'radiance' (a color)", line)
    return radiance, parsed


def _parse_traced(path, text: str, formula: dict, input_exprs: dict, enums: dict):
    """The optional ``[formula.traced]`` table, for models whose terms need traced rays
    (Whitted 1980, Hall 1983). Its ``terms = '''...'''`` lines (optional) and the
    expressions of TRACED_KEYS read the inputs and N, V, P, like ``ambient``:

        reflection    color weight of a perfect mirror reflection (k_s, or Fresnel times it)
        transmission  color weight of a sharp refraction (k_t ...)
        ior           index of refraction of that refraction
        filter        transmissivity of the medium inside per metre (light crossing d metres
                      is multiplied by filter^d)

    Returns ({key: Expr}, ir.Formula of the terms), or ({}, None) for a model without the
    table. Raises ModelError with the line.
    """
    # What a ray tracer weighs (the node backend wires these into Cycles' BSDFs; the numpy
    # pass, a local model, ignores them) and the type each must have.
    TRACED_KEYS = {"reflection": ir.COLOR, "transmission": ir.COLOR, "ior": ir.SCALAR,
                   "filter": ir.COLOR}
    table = formula.get("traced")
    if table is None:
        return {}, None
    line = _line_of(text, r"^[ \t]*\[formula\.traced\]")
    if not isinstance(table, dict):
        raise ModelError(path, "[formula.traced] must be a table of expressions", line)
    extra = sorted(set(table) - set(TRACED_KEYS) - {"terms"})
    if extra:
        raise ModelError(path, f"[formula.traced]: unknown key {', '.join(extra)} "
                               f"(keys: terms, {', '.join(TRACED_KEYS)})", line)
    scope = {**input_exprs, **{b: lighting.builtin(b) for b in AMBIENT_BUILTINS}}
    terms = ir.Formula({}, {})
    if "terms" in table:
        terms, parser = _parse_section(path, text, scope, enums, "terms", str(table["terms"]))
        scope = parser.scope
    traced = {}
    for key, type_ in TRACED_KEYS.items():
        if key not in table:
            continue
        key_line = _line_of(text, rf"^[ \t]*{key}\s*=\s*[\"']")
        try:
            expr = ir.FormulaParser(scope, enums, source=str(path), line_offset=key_line or 0
                                    ).parse_expression(str(table[key]))
        except ir.FormulaError as exc:
            raise ModelError(path, exc.message, key_line) from None
        if type_ == ir.COLOR and expr.type == ir.SCALAR:
            expr = ir.make("mul", ir.const((1.0, 1.0, 1.0), ir.COLOR), expr)
        if expr.type != type_:
            raise ModelError(path, f"[formula.traced] {key} must be a {type_}, not a "
                                   f"{expr.type}", key_line)
        traced[key] = expr
    return traced, terms


def read_model_text(path) -> str:
    """The text of a model file, after checking it is a regular file within MAX_FILE_BYTES
    (a named pipe would block ``read`` forever; a huge file would cost minutes). A UTF-8
    byte-order mark, as editors on Windows write, is dropped."""
    path = Path(path)
    try:
        info = path.stat()
        if not stat.S_ISREG(info.st_mode):
            raise ModelError(path, "is not a regular file (a folder, pipe or device): skipped")
        if info.st_size > MAX_FILE_BYTES:
            raise ModelError(path, f"is {info.st_size} bytes; a model file may have at most "
                                   f"{MAX_FILE_BYTES} (MAX_FILE_BYTES)")
        # O_NONBLOCK: should the file become a pipe after stat, open does not wait for it.
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
        with os.fdopen(fd, "rb") as handle:
            data = handle.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise ModelError(path, f"cannot be read: {exc.strerror or exc}") from None
    if len(data) > MAX_FILE_BYTES:
        raise ModelError(path, f"has more than {MAX_FILE_BYTES} bytes (MAX_FILE_BYTES)")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ModelError(path, f"is not UTF-8 text: {exc.reason} at byte {exc.start}") from None


def load_model(path) -> Model:
    """Read and parse one model file. Any problem is a ModelError naming the file (and the
    line where one is known); nothing else escapes, so one bad file cannot stop the rest."""
    text = read_model_text(path)
    try:
        return parse_model(text, path)
    except ModelError:
        raise
    except (RecursionError, MemoryError):
        raise ModelError(path, "the formula is too large or nested too deeply") from None
    except Exception as exc:  # a file is data: whatever it does, it must not escape
        raise ModelError(path, f"cannot be loaded: {type(exc).__name__}: {exc}") from None


class UnknownModelError(ValueError, KeyError):
    """A model id the registry does not have: a ValueError (bad input) that callers which
    catch KeyError still catch. Its text lists the models there are."""

    def __str__(self) -> str:
        return self.args[0]


@dataclass
class Registry:
    """Models by id, in load order, plus the errors of files that did not load."""

    models: dict[str, Model]
    errors: list[ModelError]

    def __getitem__(self, model_id: str) -> Model:
        try:
            return self.models[model_id]
        except KeyError:
            raise UnknownModelError(f"unknown model {model_id!r} (models: "
                                    f"{', '.join(self.models)})") from None

    def __contains__(self, model_id) -> bool:
        return model_id in self.models

    def __iter__(self):
        return iter(self.models.values())


def load_models(*folders) -> Registry:
    """Every ``*.toml`` in ``folders`` (default: the bundled ``nodegroups/``), sorted by name.

    A file that fails is reported in ``errors``; a later file reusing an id is an error too.
    """
    folders = folders or (BUNDLED_MODELS,)
    models, errors = {}, []
    for folder in folders:
        for path in sorted(Path(folder).glob("*.toml")):
            try:
                model = load_model(path)
            except ModelError as exc:
                errors.append(exc)
                continue
            if model.id in models:
                errors.append(ModelError(path, f"id '{model.id}' is already used by "
                                               f"{models[model.id].path}"))
                continue
            models[model.id] = model
    return Registry(models, errors)


_bundled: Registry | None = None


def bundled(*, colorbands: bool = False) -> Registry:
    """The bundled models only, loaded once (for references and tests: the product reads
    ``registry()``, which has the user's models too). As ``registry()``, each in the form
    ``without_colorbands`` gives; ``colorbands=True``: the full models, bands and all (what
    the numpy and JavaScript backends can run; ``registry(colorbands=True)`` offers them)."""
    global _bundled
    if _bundled is None:
        _bundled = load_models()
    return _bundled if colorbands else _without_colorbands(_bundled)


_forms: dict[int, tuple] = {}  # id of a registry -> (it, its models without colour bands)


def _without_colorbands(loaded: Registry) -> Registry:
    cached = _forms.get(id(loaded))
    if cached is None or cached[0] is not loaded:
        form = Registry({}, list(loaded.errors))
        for model_id, model in loaded.models.items():
            try:
                form.models[model_id] = without_colorbands(model)
            except ModelError as exc:  # one model's band must not stop the others
                form.errors.append(exc)
        cached = _forms[id(loaded)] = (loaded, form)
    return cached[1]


# The one registry the panel, the API, the CLI and the comparison read: the bundled models,
# then the user's folders by source ("preferences": the add-on's preference; "session":
# folders added by ``api.add_models_dir`` or the CLI's ``--models-dir``).
_user_folders: dict[str, tuple[str, ...]] = {}
_registry: Registry | None = None  # the models as loaded, colour bands and all


def registry(*, colorbands: bool = False) -> Registry:
    """Every model the extension offers: bundled first, then the user's folders. A user file
    that fails is in ``errors``; it never stops the others (nor the bundled ones) loading.
    By default each model in the form ``without_colorbands`` gives (what a fit and the
    CLI's listing carry, and the node groups of a look with its ramps off);
    ``colorbands=True``: the same load's full models, bands and all (what the Blender
    glue chooses, stores, applies and shades a look with: the settings, the panel, apply,
    the software pass, the API, the CLI's ``shade`` and ``render``, the comparison sheet
    and ``bench``, the explorer)."""
    global _registry
    if _registry is None:
        folders = [BUNDLED_MODELS, *(f for fs in _user_folders.values() for f in fs)]
        _registry = load_models(*dict.fromkeys(str(f) for f in folders))
    return _registry if colorbands else _without_colorbands(_registry)


def lookup(model, *, colorbands: bool = False) -> Model:
    """``model`` itself if it is a Model, else the registry's model of that id (in the form
    ``registry(colorbands=...)`` gives; UnknownModelError, a ValueError, naming the ids
    there are)."""
    return model if isinstance(model, Model) else registry(colorbands=colorbands)[model]


def switched_bands(model: Model, params: dict) -> list:
    """The colour-band inputs of ``model`` whose switch (``use_<band>``) ``params`` turns on
    (names, in file order): a look that needs a backend able to carry a band."""
    return [n for n, s in model.inputs.items()
            if s.type == "colorband" and params.get("use_" + n)]


COLORBAND_OPERATIONS = frozenset({"colorband", "colorband_alpha"})


def colorband_defaults(model: Model, bands) -> dict:
    """The values that switch the colour bands ``bands`` off, by 2.79's naming: the band
    ``x`` and every input ``x_*`` at its default, the bool ``use_x`` off."""
    bound = {}
    for band in bands:
        for name, spec in model.inputs.items():
            if name == band or name.startswith(band + "_"):
                bound[name] = spec.default
            elif name == "use_" + band:
                bound[name] = False
    return bound


def without_colorbands(model: Model) -> Model:
    """``model`` with its colour bands taken out, as the backends that cannot carry one yet
    build it: every colour-band input ``x`` is bound at its default together with its
    companions (``colorband_defaults``) and removed from the inputs; the formulas are
    folded, so no colour-band operation remains and the shading is the model's with its
    ramps off (ModelError if one does: the formula reads a band with its switch off). A
    model without a band is returned as it is."""
    bands = [n for n, s in model.inputs.items() if s.type == "colorband"]
    if not bands:
        return model
    bound = bind(model, colorband_defaults(model, bands))
    left = {n.op for n in ir.walk([bound.radiance, bound.ambient, *bound.traced.values()])}
    if left & COLORBAND_OPERATIONS:
        switches = ", ".join(f"use_{b}" for b in bands)
        raise ModelError(model.path, f"reads its colour band with {switches} off: the node "
                                     "groups cannot carry a band yet, so a band must be read "
                                     "only where its switch is on")
    return bound


def bind(model: Model, values: dict) -> Model:
    """``model`` with the inputs named in ``values`` bound as constants (each validated)
    and removed from its inputs; the formulas are folded, and only the terms that still
    compute a part of the shading are kept (the node groups frame each term by its own)."""
    constants = {n: ir.const(model.inputs[n].binding(model.inputs[n].validate(v)),
                             model.inputs[n].ir_type) for n, v in values.items()}

    def folded(formula):
        if formula is None:
            return None
        names = dict(zip(formula.names, ir.replace_inputs(list(formula.names.values()), constants)))
        return ir.Formula(names, dict(formula.lines))

    radiance, ambient, *traced = ir.replace_inputs(
        [model.radiance, model.ambient, *model.traced.values()], constants)
    result = None if model.result is None else ir.replace_inputs([model.result], constants)[0]
    terms = folded(model.terms)
    # Only the terms that still compute a part of the shading, each with some operation no
    # earlier term (the prelude's first) has: the node groups frame each term by its own.
    # A term the result formula reads summed is kept whole.
    summed = {n for n in ir.inputs_of([result])} if result is not None else set()
    needed = {id(n) for n in ir.walk([radiance, ambient, *(
        e for n, e in terms.names.items() if summed_input(n) in summed)])}

    def own(expr, owned):
        return {id(n) for n in ir.walk([expr])
                if id(n) in needed and n.op not in ("const", "input")} - owned

    owned, kept = set(), {}
    for expr in lighting.prelude().names.values():
        owned |= own(expr, owned)
    for name, expr in terms.names.items():
        members = own(expr, owned)
        if members or summed_input(name) in summed:
            kept[name] = expr
            owned |= members
    terms = ir.Formula(kept, {n: terms.lines[n] for n in kept if n in terms.lines})
    return dataclasses.replace(
        model, inputs={n: s for n, s in model.inputs.items() if n not in values},
        radiance=radiance, ambient=ambient, terms=terms,
        traced=dict(zip(model.traced, traced)), traced_terms=folded(model.traced_terms),
        result=result, result_terms=folded(model.result_terms), _used={})


def reject(model_id: str, error: ModelError) -> None:
    """Take a loaded model out of the registry with the reason (Blender refused to register
    its settings, say), until the next reload."""
    for reg in (registry(colorbands=True), registry()):  # (each has its errors list)
        reg.models.pop(model_id, None)
        reg.errors.append(error)


def user_folders() -> tuple[str, ...]:
    return tuple(dict.fromkeys(f for fs in _user_folders.values() for f in fs))


def set_user_folders(source: str, folders) -> Registry:
    """Replace the folders of one ``source`` and reload. Raises ValueError, changing
    nothing, for a folder that does not exist."""
    global _registry
    resolved = []
    for folder in folders:
        path = Path(folder).expanduser()
        if not path.is_dir():
            raise ValueError(f"models folder {str(folder)!r} is not a folder")
        resolved.append(str(path.resolve()))
    _user_folders[source] = tuple(resolved)
    _registry = None
    return registry()


def add_user_folder(source: str, folder) -> Registry:
    """Add one folder to ``source`` (kept once) and reload."""
    return set_user_folders(source, (*_user_folders.get(source, ()), folder))


def folder_report(folder, reg: Registry | None = None) -> dict:
    """What loaded from ``folder`` and what was rejected: {'loaded': [ids],
    'rejected': ['file:line: reason', ...]}."""
    reg = reg or registry()
    inside = str(Path(folder).expanduser().resolve())

    def within(path) -> bool:
        return str(Path(path).resolve().parent) == inside

    return {"loaded": [m.id for m in reg if within(m.path)],
            "rejected": [str(e) for e in reg.errors if within(e.path)]}
