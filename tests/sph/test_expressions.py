"""sph.problem.expressions: values, refusals (injection payloads, limits) and a property test."""

import ast
import builtins

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sph.problem.errors import SpecError
from sph.problem.expressions import Expression, parse_expression

RNG = np.random.default_rng(12345)
POINTS_2D = RNG.uniform(-1.0, 2.0, size=(50, 2))


def values(text, points, dim=None):
    return parse_expression(text, key="initial", dim=dim or points.shape[1])(points)


# --- values -----------------------------------------------------------------------------


def test_product_of_sines_matches_numpy():
    x, y = POINTS_2D.T
    np.testing.assert_allclose(
        values("sin(pi*x)*sin(pi*y)", POINTS_2D), np.sin(np.pi * x) * np.sin(np.pi * y), rtol=1e-15
    )


@pytest.mark.parametrize(
    "name", ["sin", "cos", "tan", "exp", "log", "sqrt", "abs", "tanh", "sinh", "cosh"]
)
def test_each_function_matches_numpy(name):
    points = RNG.uniform(0.1, 2.0, size=(20, 1))
    np.testing.assert_allclose(
        values(f"{name}(x)", points), getattr(np, name)(points[:, 0]), rtol=1e-15
    )


def test_arithmetic_operators_and_constant_e():
    x, y = POINTS_2D.T
    expected = -x + (+y) ** 2 / (1.5 - x * y) + np.e
    np.testing.assert_allclose(
        values("-x + (+y)**2 / (1.5 - x*y) + e", POINTS_2D), expected, rtol=1e-14
    )


def test_where_selects_elementwise():
    points = np.array([[0.2], [0.5], [0.7]])
    np.testing.assert_array_equal(values("where(x < 0.5, 1, 4)", points), [1.0, 4.0, 4.0])


def test_chained_comparison_is_a_conjunction():
    points = np.array([[0.1, 0.0], [0.3, 0.0], [0.5, 0.0], [0.6, 0.0]])
    np.testing.assert_array_equal(values("where(0.2 < x < 0.5, 1, 0)", points), [0, 1, 0, 0])
    # Three links, and the bare condition as the whole expression gives 1.0 / 0.0.
    points = np.array([[0.1, 0.4], [0.4, 0.1], [0.0, 1.0], [0.5, 1.5]])
    np.testing.assert_array_equal(values("0 <= x < y <= 1", points), [1.0, 0.0, 1.0, 0.0])


def test_and_or_of_comparisons():
    points = np.array([[0.1], [0.3], [0.6], [0.9]])
    np.testing.assert_array_equal(values("(x > 0.2) & (x < 0.5)", points), [0, 1, 0, 0])
    np.testing.assert_array_equal(
        values("where((x < 0.2) | (x > 0.8), 7, -1)", points), [7, -1, -1, 7]
    )


def test_min_max_of_several_arguments():
    x, y = POINTS_2D.T
    np.testing.assert_array_equal(
        values("min(x, y, 0.3)", POINTS_2D), np.minimum(np.minimum(x, y), 0.3)
    )
    np.testing.assert_array_equal(values("max(x, y)", POINTS_2D), np.maximum(x, y))


def test_z_is_available_in_three_dimensions():
    points = RNG.uniform(size=(10, 3))
    np.testing.assert_allclose(
        values("x + 10*y + 100*z", points), points @ [1.0, 10.0, 100.0], rtol=1e-15
    )


def test_constants_fold_at_parse_time():
    assert parse_expression("2*pi", key="k", dim=2).constant == 2 * np.pi
    assert parse_expression("where(1 < 2, 3, 4)", key="k", dim=1).constant == 3.0
    assert parse_expression("2*pi*x", key="k", dim=2).constant is None


@pytest.mark.parametrize("value", [1, "1"])
def test_number_gives_constant_that_broadcasts(value):
    e = parse_expression(value, key="initial", dim=2)
    assert isinstance(e, Expression)
    assert e.text == "1" and e.constant == 1.0 and isinstance(e.constant, float)
    result = e(POINTS_2D)
    assert result.shape == (len(POINTS_2D),) and result.dtype == np.float64
    np.testing.assert_array_equal(result, 1.0)
    result[0] = 5.0  # a fresh, writable array, not a read-only broadcast view
    np.testing.assert_array_equal(e(POINTS_2D), 1.0)


def test_evaluation_checks_the_point_shape():
    with pytest.raises(ValueError, match=r"\(n, 2\)"):
        parse_expression("x", key="k", dim=2)(np.zeros((4, 3)))


def test_nothing_is_evaluated_or_compiled_to_code(monkeypatch):
    real_compile = builtins.compile
    calls = []

    def ast_only_compile(source, filename, mode, flags=0, *args, **kwargs):
        calls.append(flags)
        assert flags & ast.PyCF_ONLY_AST, "compile() was asked for code, not an AST"
        return real_compile(source, filename, mode, flags, *args, **kwargs)

    def forbidden(*args, **kwargs):
        raise AssertionError("eval/exec called")

    monkeypatch.setattr(builtins, "compile", ast_only_compile)
    monkeypatch.setattr(builtins, "eval", forbidden)
    monkeypatch.setattr(builtins, "exec", forbidden)
    e = parse_expression("where(0.2 < x < 0.5, sin(pi*y), max(x, y)**2)", key="k", dim=2)
    e(POINTS_2D)
    assert calls, "ast.parse was expected to go through compile(..., PyCF_ONLY_AST)"


# --- refusals -------------------------------------------------------------------------------


def test_os_system_payload_is_refused_and_runs_nothing(tmp_path):
    marker = tmp_path / "pwned_sph_expressions"
    payload = f"__import__('os').system('touch {marker}')"
    with pytest.raises(SpecError) as info:
        parse_expression(payload, key="initial", dim=2)
    assert info.value.key == "initial"
    assert "attribute access" in str(info.value) and "system" in str(info.value)
    assert not marker.exists()


REFUSED = [
    # (value, dim, substring the message must contain)
    ("().__class__.__bases__[0].__subclasses__()", 2, "__subclasses__"),
    ("().__class__", 2, "attribute access '().__class__'"),
    ("x[0]", 2, "subscript 'x[0]'"),
    ("lambda: 1", 2, "lambda"),
    ("[x for x in ()]", 2, "list comprehension"),
    ("x.real", 2, "'x.real'"),
    ("open('f')", 2, "function 'open'"),
    ("eval('1')", 2, "function 'eval'"),
    ("globals()", 2, "function 'globals'"),
    ("__import__", 2, "name '__import__'"),
    ('"a"*10', 2, "str literal"),
    ("f'{x}'", 2, "f-string"),
    ("sin(x=1)", 2, "keyword argument 'x=1'"),
    ("sin(*x)", 2, "starred argument '*x'"),
    ("(y := 1)", 2, "assignment expression"),
    ("x if x else y", 2, "conditional expression 'x if x else y'"),
    ("x and y", 2, "'and'/'or'"),
    ("not x", 2, "'not'"),
    ("x // 2", 2, "operator '//'"),
    ("x is y", 2, "operator 'is'"),
    ("y", 1, "variable 'y' does not exist in a 1D spec"),
    ("z", 1, "variable 'z' does not exist in a 1D spec"),
    ("z", 2, "variable 'z' does not exist in a 2D spec"),
    ("True", 2, "boolean literal 'True'"),
    ("nan", 2, "name 'nan'"),
    ("1e999", 2, "number 1e999 is not finite"),
    ("1j", 2, "complex literal '1j'"),
    ("sin(x, y)", 2, "sin() takes exactly 1"),
    ("min(x)", 2, "min() takes at least 2"),
    ("where(x, 1, 2)", 2, "number 'x' is used where a comparison is expected"),
    ("-(x < 1)", 2, "comparison 'x < 1' is used where a number is expected"),
    ("(x < 1) & y", 2, "number 'y' is used where a comparison is expected"),
    ("x+" * 2000 + "x", 2, "4001 characters long, the limit is 1000"),
    ("(" * 500 + "x" + ")" * 500, 2, "1001 characters long"),
    ("(" * 300 + "x" + ")" * 300, 2, "too many nested parentheses"),
    ("sin(" * 60 + "x" + ")" * 60, 2, "nests deeper than 50 levels"),
    ("x+" * 400 + "x", 2, "nests deeper than 50 levels"),
    ("x +", 2, "cannot parse expression 'x +'"),
    ("", 2, "cannot parse expression"),
    (True, 2, "expected a number or an expression string, got True"),
    (None, 2, "got None"),
    (float("nan"), 2, "number nan is not finite"),
    (float("inf"), 2, "number inf is not finite"),
    (10**400, 2, "is not finite"),
]


@pytest.mark.parametrize("value, dim, needle", REFUSED, ids=[repr(v)[:40] for v, _, _ in REFUSED])
def test_refused_with_a_message_naming_the_token(value, dim, needle):
    with pytest.raises(SpecError) as info:
        parse_expression(value, key="conductivity", dim=dim)
    assert info.value.key == "conductivity"
    assert needle in str(info.value)


def test_refusal_of_a_node_says_what_is_allowed():
    with pytest.raises(SpecError, match=r"allowed: numbers, x, y, pi, e, .*where"):
        parse_expression("z", key="initial", dim=2)


def test_nesting_limit_is_exactly_fifty():
    points = np.ones((3, 1))
    np.testing.assert_array_equal(values("-" * 49 + "x", points), -1.0)
    with pytest.raises(SpecError, match="nests deeper than 50"):
        parse_expression("-" * 50 + "x", key="k", dim=1)


# --- property: random arithmetic trees --------------------------------------------------------
# A tree is a float, "x", ("neg", tree) or (op, tree, tree). It is rendered to text for the
# parser and evaluated directly with the same numpy ufuncs; no eval anywhere.

NUMPY_OPS = {"+": np.add, "-": np.subtract, "*": np.multiply}
leaves = st.one_of(st.floats(-10, 10, allow_nan=False, allow_infinity=False), st.just("x"))
trees = st.recursive(
    leaves,
    lambda inner: st.one_of(
        st.tuples(st.just("neg"), inner),
        st.tuples(st.sampled_from(sorted(NUMPY_OPS)), inner, inner),
    ),
    max_leaves=20,
)


def render(tree):
    if tree == "x":
        return "x"
    if isinstance(tree, float):
        return f"({tree!r})"
    if tree[0] == "neg":
        return f"(-{render(tree[1])})"
    return f"({render(tree[1])} {tree[0]} {render(tree[2])})"


def direct(tree, x):
    if tree == "x":
        return x
    if isinstance(tree, float):
        return np.float64(tree)
    if tree[0] == "neg":
        return np.negative(direct(tree[1], x))
    return NUMPY_OPS[tree[0]](direct(tree[1], x), direct(tree[2], x))


@settings(max_examples=300, deadline=None)
@given(trees)
def test_random_arithmetic_matches_direct_numpy(tree):
    points = np.linspace(-3.0, 3.0, 13)[:, None]
    e = parse_expression(render(tree), key="initial", dim=1)
    expected = np.broadcast_to(direct(tree, points[:, 0]), (len(points),))
    np.testing.assert_array_equal(e(points), expected)
    if "x" not in repr(tree):
        assert e.constant == float(direct(tree, None))
