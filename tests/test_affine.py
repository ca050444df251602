"""The affine parametric operator and its coefficient expressions (squeal.expression, squeal.affine).

Checked against independent evaluations: Python's own arithmetic on the same numbers, the
weighted sum written out by hand, and projection of the assembled matrix.
"""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest

from squeal.affine import AffineOperator, Parameter
from squeal.core.eigen import spectrum
from squeal.core.parametric import FRICTION, OperatingPoint, ParametricSystem
from squeal.errors import ParameterError, SquealError
from squeal.expression import Expression, ExpressionError


@pytest.mark.parametrize("text, values, want", [
    ("Omega_ref / Omega - 1", {"Omega": 4 * math.pi}, 1.0 / (4 * math.pi) - 1.0),
    ("(Omega / Omega_ref)**2 - 1", {"Omega": 3.0}, 8.0),
    ("1 / (2 * pi * f_ref)", {}, 1.0 / (2 * math.pi * 1600.0)),
    ("mu * direction(Omega) * k", {"mu": 0.4, "Omega": -2.0, "k": 3.0}, 0.4 * -1.0 * 3.0),
    ("mu * direction(Omega)", {"mu": 0.4, "Omega": 0.0}, 0.4),  # d = +1 at Omega = 0 (formulation.md)
    ("sqrt(k) * exp(-x) + abs(-x) ** 0.5 - log(k)", {"k": 2.0, "x": 0.3},
     math.sqrt(2.0) * math.exp(-0.3) + 0.3**0.5 - math.log(2.0)),
    ("(1 + 2j * eta) * k", {"eta": 0.01, "k": 5.0}, (1 + 0.02j) * 5.0),
])
def test_expressions_evaluate_as_python_arithmetic(text, values, want):
    e = Expression(text, constants={"Omega_ref": 1.0, "f_ref": 1600.0, "pi": math.pi})
    got = e(values)
    assert got == pytest.approx(want, rel=4 * np.finfo(float).eps)  # a few roundings of the same operations
    again = Expression(e.text)  # the canonical text reads back as the same expression
    assert again(values) == got
    assert pickle.loads(pickle.dumps(e))(values) == got
    assert e.parameters == frozenset(values) or e.is_constant


def test_text_round_trip_keeps_the_sign_of_a_power_base():
    e = Expression("c ** x", constants={"c": -2.0})
    assert e({"x": 2.0}) == 4.0 and Expression(e.text)({"x": 2.0}) == 4.0


@pytest.mark.parametrize("text, match", [
    ("__import__('os').system('true')", "not an allowed function"),
    ("k.real", "is not allowed"),
    ("k[0]", "is not allowed"),
    ("k if mu else 1", "is not allowed"),
    ("open('x')", "not an allowed function"),
    ("sqrt(k, mu)", "exactly one positional argument"),
    ("'1'", "is not a number"),
    ("True * k", "is not a number"),
    ("k +", "not an arithmetic expression"),
    ("", "empty"),
    ("mu * Omgea", r"undeclared parameter 'Omgea' \(did you mean 'Omega'\?\)"),
])
def test_expressions_refuse_anything_but_arithmetic(text, match):
    with pytest.raises(ExpressionError, match=match):
        Expression(text, parameters=("mu", "Omega", "k"))
    assert issubclass(ExpressionError, SquealError)  # the CLI reports it in one line


def test_evaluation_errors_name_the_coefficient():
    with pytest.raises(ExpressionError, match="division by zero in '1.0 / Omega'"):
        Expression("1 / Omega")({"Omega": 0.0})
    with pytest.raises(ExpressionError, match="no value for parameter 'Omega'"):
        Expression("1 / Omega")({})
    with pytest.raises(ExpressionError):
        Expression("10 ** 10 ** 10")({})  # no unbounded integer arithmetic: overflow is refused


def test_combination_folds_constants():
    k, mu = Expression.parameter("k"), Expression(FRICTION)
    assert str(mu * 1.0) == FRICTION and str(1.0 * k) == "k" and str(k + 0) == "k"
    assert (mu * k)({"mu": 0.5, "Omega": 1.0, "k": 4.0}) == 2.0
    assert str(Expression("2 * 3")) == "6.0"


def _operator(rng, n=5):
    mats = tuple(rng.standard_normal((n, n)) for _ in range(4))
    return AffineOperator(mats, (1.0, "1.0 / Omega - 1", "(Omega / 2.0)**2 - 1", FRICTION))


def test_operator_is_the_weighted_sum_and_projects_term_by_term():
    rng = np.random.default_rng(3)
    op = _operator(rng)
    p = {"Omega": -3.0, "mu": 0.6}
    by_hand = op.matrices[0] + (1 / -3.0 - 1) * op.matrices[1] + ((-3.0 / 2.0) ** 2 - 1) * op.matrices[2] \
        + (0.6 * -1.0) * op.matrices[3]
    A = op.evaluate(p)
    assert np.max(np.abs(A - by_hand)) <= 8 * np.finfo(float).eps * np.max(np.abs(by_hand))
    V = np.linalg.qr(rng.standard_normal((5, 3)))[0]
    Ap = op.project(V).evaluate(p)
    ref = V.T @ A @ V
    # projection is linear: the two orders of the same sums round differently (few eps of the terms)
    assert np.max(np.abs(Ap - ref)) <= 1e-13 * sum(np.abs(m).max() for m in op.matrices) * 5
    assert op.parameters == {"Omega", "mu"}


def test_a_system_with_coefficients_beyond_monomials():
    """1/Omega and (Omega/Omega_ref)^2 - 1 coefficients (an imported brake's): eigenvalues of the point equal those of
    the matrices assembled by hand."""
    rng = np.random.default_rng(7)
    n = 4
    M = np.eye(n)
    K0 = np.diag([1e6, 2e6, 3e6, 4e6])
    D = 0.01 * rng.standard_normal((n, n))
    G = rng.standard_normal((n, n))
    G = G - G.T
    W = 1e3 * np.diag(rng.standard_normal(n))
    system = ParametricSystem(tuple("abcd"), [M], AffineOperator((D, G), ("1 / Omega", "Omega")),
                              AffineOperator((K0, W), (1.0, "(Omega / 1.0)**2 - 1")))
    pt = system.point(0.0, 4 * math.pi)
    lam = spectrum(system.at(pt), vectors=False).eigenvalues
    w = 4 * math.pi
    ref = spectrum(ParametricSystem(tuple("abcd"), [M], [D / w + w * G], [K0 + (w**2 - 1) * W]).at(
        OperatingPoint(0.0, 0.0)), vectors=False).eigenvalues
    assert np.max(np.abs(np.sort_complex(lam) - np.sort_complex(ref))) <= 1e-12 * np.max(np.abs(ref))
    with pytest.raises(ExpressionError, match="division by zero"):
        system.at(system.point(0.0, 0.0))  # 1/Omega is not defined at rest: said, not a silent inf


def test_parameters_are_checked_by_name_and_range():
    op = AffineOperator((np.eye(2), np.eye(2)), (1.0, "k"))
    with pytest.raises(ParameterError, match="undeclared parameter 'k'"):
        ParametricSystem(("a", "b"), [np.eye(2)], [np.zeros((2, 2))], op)
    s = ParametricSystem(("a", "b"), [np.eye(2)], [np.zeros((2, 2))], op, (Parameter("k", 1.0, "N/m", lower=0.0),))
    assert s.point(0.0, 0.0).values == (("k", 1.0),)
    with pytest.raises(ParameterError, match=r"unknown parameter 'kk' \(did you mean 'k'\?\)"):
        s.point(0.0, 0.0, {"kk": 2.0})
    with pytest.raises(ParameterError, match="k must be >= 0 N/m but found -1"):
        s.point(0.0, 0.0, {"k": -1.0})
    with pytest.raises(ParameterError, match="reserved"):
        ParametricSystem(("a", "b"), [np.eye(2)], [np.eye(2)], [np.eye(2)], (Parameter("mu", 1.0),))
    with pytest.raises(ParameterError, match="not an identifier"):
        Parameter("pad modulus", 1.0)
