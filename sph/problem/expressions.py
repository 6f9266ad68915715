"""User expressions of a run spec (``initial``, ``conductivity``, ``density``, ...).

An expression is parsed with ``ast.parse(text, mode="eval")`` and every node is
checked against a whitelist; the accepted tree is turned into nested closures
that evaluate on numpy arrays. Nothing is ever ``eval``-ed or compiled to code.

Grammar (Python syntax, this subset only)::

    expr  := number | x | y | z | t | pi | e
           | expr (+ | - | * | / | **) expr | (+ | -) expr | ( expr )
           | f(expr)            f in sin cos tan exp log sqrt abs tanh sinh cosh j0 j1
           | min(expr, expr, ...) | max(expr, expr, ...)      (elementwise)
           | atan2(expr, expr)  (the angle of (x, y) = (second, first), in (-pi, pi])
           | where(cond, expr, expr)
    cond  := expr op expr [op expr ...]   op in < <= > >= == !=  (chains allowed)
           | cond & cond | cond | cond    (elementwise and / or of conditions;
                                           parenthesise: (x > 0.2) & (x < 0.5))

Only the first ``dim`` of ``x, y, z`` exist, the time ``t`` only where the key allows
it (``parse_expression(..., time=True)``: wall data and the source), and the temperature
``T`` only where the key allows it (``temperature=True``: the material keys
``conductivity``, ``density``, ``heat_capacity``, which a nonlinear run evaluates at the
current temperatures). Numbers must be finite reals.
A condition is allowed as the whole expression (it evaluates to 1.0 / 0.0), as
the first argument of ``where`` and as an operand of ``&`` and ``|``; nowhere
else. ``and``, ``or``, ``not`` and ``a if c else b`` are refused: use ``&``,
``|`` and ``where``. Text is limited to 1000 characters and 50 levels of nesting.
Evaluation runs with numpy floating-point warnings off; callers check that the
results are finite.
"""

import ast
import math
import numbers

import numpy as np

from sph.problem.errors import SpecError
from sph.problem.validate import shown

MAX_LENGTH = 1000
MAX_DEPTH = 50

VARIABLES = ("x", "y", "z")
TIME = "t"
TEMPERATURE = "T"
CONSTANTS = {"pi": np.pi, "e": np.e}
FUNCTIONS = {
    name: getattr(np, name)
    for name in ("sin", "cos", "tan", "exp", "log", "sqrt", "abs", "tanh", "sinh", "cosh")
}


def _bessel(order: int):
    """J_order of the first kind, from scipy on first use (the problem layer loads no scipy)."""

    def bessel(values):
        import scipy.special

        return (scipy.special.j0 if order == 0 else scipy.special.j1)(values)

    return bessel


FUNCTIONS |= {"j0": _bessel(0), "j1": _bessel(1)}
REDUCTIONS = {"min": np.minimum, "max": np.maximum}
PAIRS = {"atan2": np.arctan2}  # functions of two arguments: atan2(y, x), the polar angle
BINARY = {
    ast.Add: np.add,
    ast.Sub: np.subtract,
    ast.Mult: np.multiply,
    ast.Div: np.true_divide,
    ast.Pow: np.power,
}
LOGICAL = {ast.BitAnd: np.logical_and, ast.BitOr: np.logical_or}
UNARY = {ast.UAdd: np.positive, ast.USub: np.negative}
COMPARE = {
    ast.Lt: np.less,
    ast.LtE: np.less_equal,
    ast.Gt: np.greater,
    ast.GtE: np.greater_equal,
    ast.Eq: np.equal,
    ast.NotEq: np.not_equal,
}
# What a refused node or operator is called in the message; the class name otherwise.
REFUSED = {
    ast.Attribute: "attribute access",
    ast.Subscript: "subscript",
    ast.Lambda: "lambda",
    ast.ListComp: "list comprehension",
    ast.SetComp: "set comprehension",
    ast.DictComp: "dict comprehension",
    ast.GeneratorExp: "generator expression",
    ast.IfExp: "conditional expression",
    ast.BoolOp: "'and'/'or'",
    ast.NamedExpr: "assignment expression ':='",
    ast.Starred: "starred argument",
    ast.JoinedStr: "f-string",
    ast.Tuple: "tuple",
    ast.List: "list",
    ast.Dict: "dict",
    ast.Set: "set",
    ast.Await: "await",
    ast.Yield: "yield",
    ast.YieldFrom: "yield",
    ast.FloorDiv: "operator '//'",
    ast.Mod: "operator '%'",
    ast.MatMult: "operator '@'",
    ast.LShift: "operator '<<'",
    ast.RShift: "operator '>>'",
    ast.BitXor: "operator '^'",
    ast.Invert: "operator '~'",
    ast.Not: "'not'",
    ast.Is: "operator 'is'",
    ast.IsNot: "operator 'is not'",
    ast.In: "operator 'in'",
    ast.NotIn: "operator 'not in'",
}
USE_INSTEAD = {
    ast.IfExp: "use where(cond, a, b)",
    ast.BoolOp: "use & and | between parenthesised comparisons",
    ast.Not: "use the opposite comparison",
}
ALLOWED = (
    "allowed: numbers, {variables}, pi, e, + - * / **, comparisons, & |, "
    + " ".join(FUNCTIONS)
    + " min max atan2 where"
)

NUMBER, CONDITION = "number", "condition"
FD_STEP = 1e-6  # the central difference in T, relative to max(1, |T|)


def temperature_derivative(values, T):
    """d values / dT at the temperatures T by a central difference, step FD_STEP max(1, |T|)
    (error about 1e-11 relative for a smooth material): ``values(T)`` is a material of T
    evaluated at T (any array of the shape of T's last axes)."""
    T = np.asarray(T, dtype=np.float64)
    step = FD_STEP * np.maximum(1.0, np.abs(T))
    return (values(T + step) - values(T - step)) / (2 * step)


class Expression:
    """A parsed expression: ``e(points, t)`` maps (n, dim) points (and the time t, for an
    expression that may use it) to (n,) float64 values. ``constant`` is its value when it
    uses no variable, ``uses_time`` says whether it uses t, ``uses_temperature`` whether it
    uses T and ``uses_space`` whether it uses a coordinate."""

    def __init__(
        self,
        text,
        dim,
        function,
        constant,
        uses_time=False,
        uses_temperature=False,
        uses_space=None,
    ):
        self.text = text
        self.dim = dim
        self.constant = constant
        self.uses_time = uses_time
        self.uses_temperature = uses_temperature
        # without a record (a subclass, a number): any non-constant field uses space
        self.uses_space = (constant is None) if uses_space is None else uses_space
        self._function = function

    def __call__(self, points, t=0.0, T=None):
        """The values at ``points`` (n, dim), at time t and, for an expression of the
        temperature, at the temperatures ``T`` ((n,) or a number; required then)."""
        points = np.asarray(points, dtype=np.float64)
        if points.ndim != 2 or points.shape[1] != self.dim:
            raise ValueError(f"expected points of shape (n, {self.dim}), got {points.shape}")
        if T is None:
            if self.uses_temperature:
                raise ValueError(f"{self.text!r} depends on the temperature T: give T")
            T = np.float64(0.0)
        with np.errstate(all="ignore"):
            values = self._function((*points.T, np.float64(t), T))
        return np.array(np.broadcast_to(np.asarray(values, dtype=np.float64), (len(points),)))

    def of_temperature(self, T, t=0.0):
        """The values of an expression that uses no coordinate at the temperatures ``T``
        (an array, any shape; no points needed: the quadrature of a pair's conductivity
        evaluates k at a few temperatures per pair)."""
        assert not self.uses_space, "an expression of the coordinates needs points"
        T = np.asarray(T, dtype=np.float64)
        zeros = (np.float64(0.0),) * self.dim
        with np.errstate(all="ignore"):
            values = self._function((*zeros, np.float64(t), T))
        return np.array(np.broadcast_to(np.asarray(values, dtype=np.float64), T.shape))

    def __repr__(self):
        return f"Expression({self.text!r}, dim={self.dim})"


def parse_expression(value, key, dim, time=False, temperature=False):
    """Parse a number or an expression string of the run spec key ``key`` (``time``: it
    may use t as well as the coordinates; ``temperature``: it may use T).

    Raises ``SpecError(key, ...)`` naming the offending token for anything outside
    the grammar of the module docstring.
    """
    if isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_)):
        number = _finite(value, shown(value), key)  # str() of a huge int can fail
        return Expression(str(value), dim, lambda coords: number, number)
    if not isinstance(value, str):
        raise SpecError(key, f"expected a number or an expression string, got {shown(value)}")
    if len(value) > MAX_LENGTH:
        raise SpecError(
            key, f"expression is {len(value)} characters long, the limit is {MAX_LENGTH}"
        )
    source = value.strip()
    try:
        tree = ast.parse(source, mode="eval")
    except (SyntaxError, ValueError, RecursionError, MemoryError) as error:
        detail = getattr(error, "msg", None) or str(error) or type(error).__name__
        raise SpecError(key, f"cannot parse expression {_short(value)!r}: {detail}") from None
    builder = _Builder(source, key, dim, time, temperature)
    function, _, uses_variables = builder.build(tree.body, 1)
    constant = None
    if not uses_variables:
        with np.errstate(all="ignore"):
            constant = float(function(()))
    return Expression(
        value,
        dim,
        function,
        constant,
        uses_time=builder.uses_time,
        uses_temperature=builder.uses_temperature,
        uses_space=builder.uses_space,
    )


def _finite(number, token, key):
    try:
        result = float(number)
    except OverflowError:
        result = math.inf
    if not math.isfinite(result):
        raise SpecError(key, f"number {_short(token)} is not finite; numbers must be finite reals")
    return result


def _short(token, limit=40):
    return token if len(token) <= limit else token[: limit - 3] + "..."


class _Builder:
    """Checks one parsed tree and turns it into closures over the coordinate columns."""

    def __init__(self, source, key, dim, time=False, temperature=False):
        self.source, self.key, self.dim, self.time = source, key, dim, time
        self.temperature = temperature
        self.uses_time = self.uses_temperature = self.uses_space = False

    def refuse(self, node, what, why="is not allowed", allowed=True):
        """Refuse ``node``, naming it (an excerpt) and, with ``allowed``, what is allowed."""
        token = _short(ast.get_source_segment(self.source, node) or type(node).__name__)
        names = VARIABLES[: self.dim] + (TIME,) * self.time + (TEMPERATURE,) * self.temperature
        forms = ALLOWED.format(variables=", ".join(names))
        raise SpecError(self.key, f"{what} {token!r} {why}" + (f"; {forms}" if allowed else ""))

    def refuse_kind(self, node, kind):
        """Refuse ``node`` because of ``kind``: its own class or the class of its operator."""
        hint = USE_INSTEAD.get(kind)
        why = f"is not allowed ({hint})" if hint else "is not allowed"
        self.refuse(node, REFUSED.get(kind, kind.__name__), why)

    def build(self, node, depth):
        """Return (closure, kind, uses_variables) of ``node`` at nesting ``depth``.

        The children of ``node`` are built at ``depth + 1``; constant subtrees are folded.
        """
        if depth > MAX_DEPTH:
            self.refuse(
                node, "sub-expression", f"nests deeper than {MAX_DEPTH} levels", allowed=False
            )
        function, kind, uses_variables = self._node(node, depth + 1)
        if not uses_variables:
            with np.errstate(all="ignore"):
                folded = function(())
            function = lambda coords: folded  # noqa: E731
        return function, kind, uses_variables

    def operand(self, node, depth, kind):
        function, got, uses_variables = self.build(node, depth)
        if got != kind and kind == NUMBER:
            self.refuse(
                node, "comparison", "is used where a number is expected (use where(cond, a, b))"
            )
        if got != kind:
            self.refuse(node, "number", "is used where a comparison is expected (e.g. x > 0.5)")
        return function, uses_variables

    def _node(self, node, depth):
        if isinstance(node, ast.Constant):
            value = node.value
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                kind = "boolean" if isinstance(value, bool) else type(value).__name__
                self.refuse(node, f"{kind} literal")
            number = np.float64(_finite(value, ast.get_source_segment(self.source, node), self.key))
            return (lambda coords: number), NUMBER, False
        if isinstance(node, ast.Name):
            return self._name(node)
        if isinstance(node, ast.BinOp) and type(node.op) in BINARY:
            op = BINARY[type(node.op)]
            (left, lv), (right, rv) = (
                self.operand(n, depth, NUMBER) for n in (node.left, node.right)
            )
            return (lambda coords: op(left(coords), right(coords))), NUMBER, lv or rv
        if isinstance(node, ast.BinOp) and type(node.op) in LOGICAL:
            op = LOGICAL[type(node.op)]
            (left, lv), (right, rv) = (
                self.operand(n, depth, CONDITION) for n in (node.left, node.right)
            )
            return (lambda coords: op(left(coords), right(coords))), CONDITION, lv or rv
        if isinstance(node, ast.UnaryOp) and type(node.op) in UNARY:
            op = UNARY[type(node.op)]
            inner, uses_variables = self.operand(node.operand, depth, NUMBER)
            return (lambda coords: op(inner(coords))), NUMBER, uses_variables
        if isinstance(node, ast.Compare):
            return self._compare(node, depth)
        if isinstance(node, ast.Call):
            return self._call(node, depth)
        self.refuse_kind(
            node, type(node.op) if isinstance(node, (ast.BinOp, ast.UnaryOp)) else type(node)
        )

    def _name(self, node):
        if node.id in VARIABLES[: self.dim]:
            axis = VARIABLES.index(node.id)
            self.uses_space = True
            return (lambda coords: coords[axis]), NUMBER, True
        if node.id in CONSTANTS:
            constant = np.float64(CONSTANTS[node.id])
            return (lambda coords: constant), NUMBER, False
        if node.id == TIME and self.time:
            self.uses_time = True
            return (lambda coords: coords[-2]), NUMBER, True
        if node.id == TEMPERATURE and self.temperature:
            self.uses_temperature = True
            return (lambda coords: coords[-1]), NUMBER, True
        if node.id == TEMPERATURE:
            self.refuse(
                node,
                "variable",
                "is not allowed here: only the material (conductivity, density, "
                "heat_capacity) may depend on the temperature",
            )
        if node.id == TIME:
            self.refuse(
                node,
                "variable",
                "is not allowed here: only the wall data (value, "
                "flux, T_inf) and the source may depend on time",
            )
        if node.id in VARIABLES:
            self.refuse(node, "variable", f"does not exist in a {self.dim}D spec")
        self.refuse(node, "name")

    def _compare(self, node, depth):
        for op in node.ops:
            if type(op) not in COMPARE:
                self.refuse_kind(node, type(op))
        ops = [COMPARE[type(op)] for op in node.ops]
        operands = [self.operand(n, depth, NUMBER) for n in [node.left, *node.comparators]]
        functions = [function for function, _ in operands]

        def compare(coords):
            values = [function(coords) for function in functions]
            result = ops[0](values[0], values[1])
            for op, a, b in zip(ops[1:], values[1:], values[2:]):
                result = np.logical_and(result, op(a, b))
            return result

        return compare, CONDITION, any(uses for _, uses in operands)

    def _call(self, node, depth):
        name = node.func.id if isinstance(node.func, ast.Name) else None
        if name is None:
            self.build(node.func, depth)  # refuses attribute access, subscripts, ...
            self.refuse(node.func, "calling")
        if (
            name not in FUNCTIONS
            and name not in REDUCTIONS
            and name not in PAIRS
            and name != "where"
        ):
            self.refuse(node.func, "function")
        if node.keywords:
            self.refuse(node.keywords[0], "keyword argument")
        arity = {"where": (3, 3)}.get(
            name, (2, None) if name in REDUCTIONS else (2, 2) if name in PAIRS else (1, 1)
        )
        count = len(node.args)
        if count < arity[0] or (arity[1] is not None and count > arity[1]):
            expected = f"exactly {arity[0]}" if arity[0] == arity[1] else f"at least {arity[0]}"
            self.refuse(node, "call", f"has {count} argument(s) but {name}() takes {expected}")
        kinds = [CONDITION, NUMBER, NUMBER] if name == "where" else [NUMBER] * count
        args = [self.operand(arg, depth, kind) for arg, kind in zip(node.args, kinds)]
        functions = [function for function, _ in args]
        uses_variables = any(uses for _, uses in args)
        if name == "where":
            cond, a, b = functions
            return (
                (lambda coords: np.where(cond(coords), a(coords), b(coords))),
                NUMBER,
                uses_variables,
            )
        if name in PAIRS:
            pair, (first, second) = PAIRS[name], functions
            return (lambda coords: pair(first(coords), second(coords))), NUMBER, uses_variables
        if name in REDUCTIONS:
            reduce = REDUCTIONS[name]

            def reduction(coords):
                result = functions[0](coords)
                for function in functions[1:]:
                    result = reduce(result, function(coords))
                return result

            return reduction, NUMBER, uses_variables
        function, (inner,) = FUNCTIONS[name], functions
        return (lambda coords: function(inner(coords))), NUMBER, uses_variables
