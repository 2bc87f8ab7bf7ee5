"""The formula IR: a small typed expression DAG parsed from model-file text.

A formula is a few lines of Python *syntax* (never executed): assignments whose right-hand
sides use arithmetic, comparisons, ``a if cond else b`` and a whitelist of functions.
Python's ``ast`` parses the text; :class:`FormulaParser` checks every name and type and
builds :class:`Expr` nodes.

The operations, their types and what each computes (the semantics of the Blender node it
maps onto, so the numpy backend and the shader-node backend cannot disagree) are
``core.operations``; folding a constant node computes it there too.

Types: ``scalar`` (one float), ``vector`` (xyz) and ``color`` (linear RGB). Vectors and
colors never mix; a scalar broadcasts over either.

Nodes are interned: building the same expression twice returns the same object, so common
subexpressions exist once and identity comparison is structural comparison.
"""

from __future__ import annotations

import ast
import math
import weakref
from dataclasses import dataclass

from .operations import COLOR, COLORBAND, SCALAR, TYPES, VECTOR  # the IR's types: ir.SCALAR, ...
from .operations import MAX_COLORBAND_STOPS, OPERATIONS, SCALAR_OPERATIONS, Components, walk


#: Limits on formula text, checked on the syntax tree before any IR is built, so a hostile
#: file costs little and fails with its line (docs/extending.md, "Limits").
MAX_FORMULA_NODES = 20_000  # syntax-tree nodes in one formula text
MAX_NESTING = 100  # sub-expressions inside sub-expressions; a chain a + b + c ... is flat


class FormulaError(ValueError):
    """A formula that cannot be accepted. ``line`` is 1-based within ``source`` when known."""

    def __init__(self, message: str, *, source: str = "", line: int | None = None):
        self.message = message
        self.source = source
        self.line = line
        where = source + (f":{line}" if line is not None else "")
        super().__init__(f"{where}: {message}" if where else message)


class Expr:
    """One interned node of the typed IR.

    op: 'const' (value: float, or a 3-tuple for vector/color), 'input' (value: the name),
    or a key of OPERATIONS (args: child Exprs). ``type`` is one of TYPES.
    """

    __slots__ = ("op", "type", "args", "value", "__weakref__")
    _interned: "weakref.WeakValueDictionary[tuple, Expr]" = weakref.WeakValueDictionary()

    def __new__(cls, op: str, type_: str, args: tuple = (), value=None):
        key = (op, type_, value, *map(id, args))
        node = cls._interned.get(key)
        if node is None:
            node = object.__new__(cls)
            node.op, node.type, node.args, node.value = op, type_, tuple(args), value
            cls._interned[key] = node
        return node

    def __repr__(self) -> str:
        if self.op == "const":
            return repr(self.value)
        if self.op == "input":
            return str(self.value)
        return f"{self.op}({', '.join(map(repr, self.args))})"

    @property
    def is_const(self) -> bool:
        return self.op == "const"


def const(value, type_: str = SCALAR) -> Expr:
    if type_ == SCALAR:
        return Expr("const", SCALAR, (), float(value))
    if type_ == COLORBAND:  # the stops, each (position, r, g, b, a)
        return Expr("const", COLORBAND, (), tuple(tuple(float(v) for v in stop) for stop in value))
    return Expr("const", type_, (), tuple(float(v) for v in value))


def inp(name: str, type_: str) -> Expr:
    return Expr("input", type_, (), name)


def replace_inputs(exprs, mapping: dict) -> list:
    """``exprs`` with the input nodes named in ``mapping`` replaced by the Exprs it gives,
    rebuilt through ``make`` (so what becomes constant is folded) with one memo, so shared
    subexpressions stay shared."""
    return replace_nodes(exprs, {n: mapping[n.value] for n in walk(exprs)
                                 if n.op == "input" and n.value in mapping})


def replace_nodes(exprs, mapping: dict) -> list:
    """``exprs`` with each node that is a key of ``mapping`` (any node, e.g. the prelude's
    ``L``) replaced by its value, rebuilt as ``replace_inputs`` does."""
    by_id = {id(node): new for node, new in mapping.items()}
    rebuilt: dict[int, Expr] = {}
    for node in walk(exprs):
        if id(node) in by_id:
            rebuilt[id(node)] = by_id[id(node)]
        elif node.args:
            args = tuple(rebuilt[id(a)] for a in node.args)
            same = all(new is old for new, old in zip(args, node.args))
            rebuilt[id(node)] = node if same else make(node.op, *args)
        else:
            rebuilt[id(node)] = node
    return [rebuilt[id(e)] for e in exprs]


def inputs_of(roots) -> dict[str, str]:
    """Names and types of the inputs the expressions read."""
    return {n.value: n.type for n in walk(roots) if n.op == "input"}


# --------------------------------------------------------------------------------------
# Typing rules
# --------------------------------------------------------------------------------------

def _broadcast(op: str, a: Expr, b: Expr) -> str:
    if a.type == b.type:
        return a.type
    if a.type == SCALAR:
        return b.type
    if b.type == SCALAR:
        return a.type
    raise TypeError(f"'{op}' cannot combine a {a.type} with a {b.type}")


def _need(op: str, arg: Expr, *types: str) -> None:
    if arg.type not in types:
        raise TypeError(f"'{op}' takes {' or '.join(types)} arguments, got a {arg.type}")


def make(op: str, *args: Expr) -> Expr:
    """Build a typed node, checking its argument types, folding it when all args are constant."""
    spec = OPERATIONS[op]
    if len(args) != spec.arity:
        raise TypeError(f"'{op}' takes {spec.arity} arguments, got {len(args)}")
    if op in ("add", "sub", "mul", "div", "max", "min"):
        type_ = _broadcast(op, *args)
    elif op in ("neg", "abs"):
        type_ = args[0].type
    elif op in SCALAR_OPERATIONS:
        for a in args:
            _need(op, a, SCALAR)
        type_ = SCALAR
    elif op == "select":
        _need(op, args[0], SCALAR)
        type_ = _broadcast(op, args[1], args[2])
    elif op in ("dot", "cross", "reflect"):
        for a in args:
            _need(op, a, VECTOR)
        type_ = SCALAR if op == "dot" else VECTOR
    elif op in ("length", "normalize"):
        _need(op, args[0], VECTOR)
        type_ = SCALAR if op == "length" else VECTOR
    elif op == "combine":
        for a in args:
            _need(op, a, SCALAR)
        type_ = VECTOR
    elif op == "luminance":
        _need(op, args[0], COLOR)
        type_ = SCALAR
    elif op in ("colorband", "colorband_alpha"):
        _need(op, args[0], COLORBAND)
        for a in args[1:]:
            _need(op, a, SCALAR)
        type_ = COLOR if op == "colorband" else SCALAR
    elif op == "ramp_blend":
        for a, wanted in zip(args, (SCALAR, COLOR, SCALAR, COLOR)):
            _need(op, a, wanted)
        type_ = COLOR
    else:  # pragma: no cover - OPERATIONS and this table are kept in step
        raise KeyError(op)
    if op == "select" and args[0].is_const:  # a known choice: only its branch remains
        chosen = args[1] if args[0].value != 0 else args[2]
        if chosen.type == type_:
            return chosen
    node = Expr(op, type_, args)
    if all(a.is_const for a in args):
        return _fold(node)
    simpler = _identity(op, type_, args)
    return node if simpler is None else simpler


def _is_number(expr: Expr, number: float) -> bool:
    """True for a constant whose every component is ``number``."""
    if not expr.is_const:
        return False
    values = expr.value if isinstance(expr.value, tuple) else (expr.value,)
    return all(v == number for v in values)


def _identity(op: str, type_: str, args: tuple):
    """The simplifications of ``program.Lowering`` that a constant operand allows (x + 0,
    x * 1, x * 0 = 0, 0 / x = 0, x / 1, a select with a constant condition), so that binding
    inputs as constants (a light's kind, say) removes what they switch off for every
    backend. None when nothing simplifies; an operand is returned only when it already has
    the node's type (a scalar is never returned for a vector)."""
    def keep(expr):
        return expr if expr.type == type_ else None

    a = args[0]
    b = args[1] if len(args) > 1 else None
    zero = const(0.0) if type_ == SCALAR else const((0.0, 0.0, 0.0), type_)
    if op == "add":
        if _is_number(a, 0.0):
            return keep(b)
        if _is_number(b, 0.0):
            return keep(a)
    elif op == "sub" and _is_number(b, 0.0):
        return keep(a)
    elif op == "mul":
        if _is_number(a, 0.0) or _is_number(b, 0.0):
            return zero
        if _is_number(a, 1.0):
            return keep(b)
        if _is_number(b, 1.0):
            return keep(a)
    elif op == "div":
        if _is_number(a, 0.0) or _is_number(b, 0.0):
            return zero  # x / 0 = 0 (Math > Divide), 0 / x = 0
        if _is_number(b, 1.0):
            return keep(a)
    elif op == "select" and a.is_const:
        return keep(args[1] if a.value != 0 else args[2])
    return None


def _fold(node: Expr) -> Expr:
    """Evaluate an all-constant node with the numpy backend's own semantics."""
    values = Components().apply(node.op, [(a.value,) if a.type == SCALAR else a.value
                                          for a in node.args])
    if node.type == SCALAR:
        return const(values[0])
    return const(values, node.type)


# --------------------------------------------------------------------------------------
# The parser: Python syntax -> typed IR
# --------------------------------------------------------------------------------------

_BINOPS = {ast.Add: "add", ast.Sub: "sub", ast.Mult: "mul", ast.Div: "div", ast.Pow: "pow"}
_COMPARE = {ast.Gt: "gt", ast.Lt: "lt", ast.GtE: "ge", ast.LtE: "le", ast.Eq: "eq",
            ast.NotEq: "ne"}
_CONSTANTS = {"pi": math.pi}


def _clamp(x, lo, hi):
    return make("min", make("max", x, lo), hi)


def _smoothstep(e0, e1, x):
    t = _clamp(make("div", make("sub", x, e0), make("sub", e1, e0)), const(0.0), const(1.0))
    return make("mul", make("mul", t, t), make("sub", const(3.0), make("mul", const(2.0), t)))


def _mix(a, b, t):
    return make("add", a, make("mul", make("sub", b, a), t))


def _compare(op: str, a: Expr, b: Expr) -> Expr:
    """ge/le/ne in terms of the three compare nodes Blender has."""
    if op in ("gt", "lt", "eq"):
        return make(op, a, b)
    inverse = {"ge": "lt", "le": "gt", "ne": "eq"}[op]
    return make("sub", const(1.0), make(inverse, a, b))


# name -> (number of args, builder). Each builds from the primitive operations above.
FUNCTIONS = {
    "dot": (2, lambda a, b: make("dot", a, b)),
    "cross": (2, lambda a, b: make("cross", a, b)),
    "length": (1, lambda a: make("length", a)),
    "normalize": (1, lambda a: make("normalize", a)),
    "reflect": (2, lambda i, n: make("reflect", i, n)),
    "max": (2, lambda a, b: make("max", a, b)),
    "min": (2, lambda a, b: make("min", a, b)),
    "abs": (1, lambda a: make("abs", a)),
    "sqrt": (1, lambda a: make("sqrt", a)),
    "exp": (1, lambda a: make("exp", a)),
    "log": (1, lambda a: make("log", a)),
    "pow": (2, lambda a, b: make("pow", a, b)),
    "floor": (1, lambda a: make("floor", a)),
    "fmod": (2, lambda a, b: make("fmod", a, b)),
    "acos": (1, lambda a: make("acos", a)),
    "sin": (1, lambda a: make("sin", a)),
    "cos": (1, lambda a: make("cos", a)),
    "tan": (1, lambda a: make("tan", a)),
    "clamp": (3, _clamp),
    "mix": (3, _mix),
    "smoothstep": (3, _smoothstep),
    "vec3": (3, lambda x, y, z: make("combine", x, y, z)),
    # Blender Internal's ramps (operations.Components.colorband / ramp_blend): a colour
    # band input, its interpolation (a choice input) and where to read it
    "ramp": (3, lambda band, interpolation, x: make("colorband", band, interpolation, x)),
    "ramp_alpha": (3, lambda band, interpolation, x: make("colorband_alpha", band,
                                                          interpolation, x)),
    "ramp_blend": (4, lambda mode, base, fac, color: make("ramp_blend", mode, base, fac, color)),
    "luminance": (1, lambda c: make("luminance", c)),
}


@dataclass
class Formula:
    """Parsed statements: ``names`` maps each assigned name to its expression, in order."""

    names: dict[str, Expr]
    lines: dict[str, int]  # name -> source line, for error messages and node frames

    def __getitem__(self, name: str) -> Expr:
        return self.names[name]


class FormulaParser:
    """Parse formula text against the declared names.

    scope: name -> Expr of everything the formula may read (inputs, built-ins).
    enums: input name -> its choices, so that ``falloff == "inverse"`` compares indices.
    """

    def __init__(self, scope: dict[str, Expr], enums: dict[str, list[str]] | None = None,
                 *, source: str = "", line_offset: int = 0):
        self.scope = dict(scope)
        self.enums = enums or {}
        self.source = source
        self.line_offset = line_offset

    def error(self, node: ast.AST | None, message: str) -> FormulaError:
        line = getattr(node, "lineno", None)
        return FormulaError(message, source=self.source,
                            line=None if line is None else line + self.line_offset)

    def _syntax_tree(self, text: str, mode: str) -> ast.AST:
        """``ast.parse`` of ``text``, its size and nesting checked against the limits."""
        try:
            tree = ast.parse(text, mode=mode)
        except SyntaxError as exc:
            line = ((exc.lineno or 0) + self.line_offset if mode == "exec"
                    else self.line_offset or None)  # an expression sits on its key's line
            raise FormulaError(f"syntax error: {exc.msg}", source=self.source,
                               line=line) from None
        except (RecursionError, MemoryError):
            raise FormulaError(f"the formula is nested too deeply (at most {MAX_NESTING} "
                               "levels): name the inner parts", source=self.source,
                               line=self._deepest_line(text, mode)) from None
        # Depth as _expression recurses: the left operand of a binary operator is walked
        # in a loop (a long sum is flat), every other child is one level deeper.
        count, stack = 0, [(tree, 0)]
        while stack:
            node, depth = stack.pop()
            count += 1
            if count > MAX_FORMULA_NODES:
                raise FormulaError(f"the formula is too long (more than {MAX_FORMULA_NODES} "
                                   "syntax nodes)", source=self.source,
                                   line=self.line_offset or None)
            if depth > MAX_NESTING:
                raise self.error(node, f"the formula is nested too deeply (at most "
                                       f"{MAX_NESTING} levels): name the inner parts")
            if isinstance(node, ast.BinOp):
                stack.append((node.left, depth))
                stack.append((node.right, depth + 1))
            else:
                stack.extend((child, depth + 1) for child in ast.iter_child_nodes(node))
        return tree

    def _deepest_line(self, text: str, mode: str) -> int | None:
        """The line Python's own parser gave up on (it says no line): the first that fails
        alone. Formula lines are short statements, so this costs little."""
        if mode == "exec":
            for number, line in enumerate(text.splitlines(), 1):
                try:
                    ast.parse(line.strip() or "pass")
                except (RecursionError, MemoryError):
                    return number + self.line_offset
                except SyntaxError:
                    continue
        return self.line_offset or None

    def parse(self, text: str) -> Formula:
        tree = self._syntax_tree(text, "exec")
        names, lines = {}, {}
        for stmt in tree.body:
            if not (isinstance(stmt, ast.Assign) and len(stmt.targets) == 1
                    and isinstance(stmt.targets[0], ast.Name)):
                raise self.error(stmt, "each line must be 'name = expression'")
            name = stmt.targets[0].id
            if name in self.scope or name in _CONSTANTS or name in FUNCTIONS:
                raise self.error(stmt, f"'{name}' is already defined; names are assigned once")
            expr = self.expression(stmt.value)
            self.scope[name] = names[name] = expr
            lines[name] = stmt.lineno + self.line_offset
        return Formula(names, lines)

    def parse_expression(self, text: str) -> Expr:
        return self.expression(self._syntax_tree(text.strip(), "eval").body)

    def expression(self, node: ast.AST) -> Expr:
        try:
            return self._expression(node)
        except TypeError as exc:
            raise self.error(node, str(exc)) from None

    def _expression(self, node: ast.AST) -> Expr:
        if isinstance(node, ast.Constant) and type(node.value) in (int, float, bool):
            return const(float(node.value))
        if isinstance(node, ast.Name):
            if node.id in self.scope:
                return self.scope[node.id]
            if node.id in _CONSTANTS:
                return const(_CONSTANTS[node.id])
            if node.id in ("True", "False"):
                return const(1.0 if node.id == "True" else 0.0)
            known = ", ".join(sorted(self.scope))
            raise self.error(node, f"unknown name '{node.id}' (known: {known})")
        if isinstance(node, ast.BinOp) and type(node.op) in _BINOPS:
            spine = []  # a + b + c nests to the left: walk it in a loop, not by recursion
            while isinstance(node, ast.BinOp) and type(node.op) in _BINOPS:
                spine.append(node)
                node = node.left
            value = self.expression(node)
            for binop in reversed(spine):
                right = self.expression(binop.right)
                try:
                    value = make(_BINOPS[type(binop.op)], value, right)
                except TypeError as exc:
                    raise self.error(binop, str(exc)) from None
            return value
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
            operand = self.expression(node.operand)
            return make("neg", operand) if isinstance(node.op, ast.USub) else operand
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.Not):
            return make("eq", self.expression(node.operand), const(0.0))
        if isinstance(node, ast.IfExp):
            return make("select", self.expression(node.test), self.expression(node.body),
                        self.expression(node.orelse))
        if isinstance(node, ast.BoolOp):
            values = [self.expression(v) for v in node.values]
            combine = "min" if isinstance(node.op, ast.And) else "max"
            result = make("sub", const(1.0), make("eq", values[0], const(0.0)))
            for v in values[1:]:
                result = make(combine, result, make("sub", const(1.0), make("eq", v, const(0.0))))
            return result
        if isinstance(node, ast.Compare):
            if len(node.ops) != 1 or type(node.ops[0]) not in _COMPARE:
                raise self.error(node, "compare two values at a time (a < b, not a < b < c)")
            left, right = node.left, node.comparators[0]
            return _compare(_COMPARE[type(node.ops[0])], *self._compared(left, right))
        if isinstance(node, ast.Call):
            if not isinstance(node.func, ast.Name) or node.func.id not in FUNCTIONS:
                name = getattr(node.func, "id", ast.unparse(node.func))
                raise self.error(node, f"unknown function '{name}' "
                                       f"(allowed: {', '.join(sorted(FUNCTIONS))})")
            if node.keywords:
                raise self.error(node, "functions take positional arguments only")
            arity, build = FUNCTIONS[node.func.id]
            if len(node.args) != arity:
                raise self.error(node, f"'{node.func.id}' takes {arity} arguments, "
                                       f"got {len(node.args)}")
            return build(*(self.expression(a) for a in node.args))
        raise self.error(node, f"'{ast.unparse(node)}' is not allowed in a formula")

    def _compared(self, left: ast.AST, right: ast.AST) -> tuple[Expr, Expr]:
        """Both sides of a comparison; a string is an enum choice compared by index."""
        strings = [isinstance(s, ast.Constant) and isinstance(s.value, str) for s in (left, right)]
        if not any(strings):
            return self.expression(left), self.expression(right)
        name_node, text_node = (right, left) if strings[0] else (left, right)
        name = getattr(name_node, "id", None)
        if name not in self.enums:
            raise self.error(name_node, "only a choice input can be compared with a string")
        choices = self.enums[name]
        if text_node.value not in choices:
            raise self.error(text_node, f"'{text_node.value}' is not a choice of '{name}' "
                                        f"({', '.join(choices)})")
        return self.scope[name], const(float(choices.index(text_node.value)))
