"""Derive the two-piece-dumbbell equations of motion with sympy and write
``tss_gym/dynamics/_generated.py``.

This is the single source of truth for the equations. The geometry (docs/MODEL.md) is
written once per formulation as the positions of A, B and D; everything else is
derived from it by Lagrange's equations

    d/dt(dT/dq_dot) - dT/dq + dV/dq = Q        =>   M(q) q_ddot + h(q, q_dot) = Q

with T = 1/2 sum m_i |v_i|^2 and V = sum m_i U(|R_i|^2), where U is the potential per unit mass
of the Earth's central field with its J2 zonal term, in the equatorial plane (docs/MODEL.md):

    U(d) = -mu / d^(1/2) - mu J2 Re^2 / (2 d^(3/2)),    d = |R|^2.

The Lagrangian is evaluated in the frame that rotates with the reference point
(angle nu), where positions do not depend on nu and an inertial velocity is
d/dt R' + nu_dot * perp(R'). This is the same Lagrangian (|v| is frame-free) but
the generated code is free of nu, which is cyclic.

How the terms are written, for a cheap evaluation per state:

- The angles enter only through c_k = cos(theta_k), s_k = sin(theta_k), taken as
  polynomial variables with s_k^2 = 1 - c_k^2; the segment lengths through l1 and
  l2 = L - l1 (L itself never multiplies a state). Everything except gravity is then a
  polynomial in (l1, l2, c_k, s_k, rates), reduced to a canonical form.
- Gravity: with d_i = |R_i|^2 (a polynomial of the same kind), dV/dq = sum m_i U'(d_i) dd_i/dq
  and U'(d) = mu/2 d^(-3/2) (1 + 3/2 J2 Re^2 / d), so dV/dq = mu/2 sum m_i g_i dd_i/dq with
  g_i = d_i^(-3/2) (1 + 3/2 J2 Re^2 / d_i) (checked against U when the terms are derived). Each
  g_i is evaluated once per state as (1 + k_J / d_i) / (d_i sqrt(d_i)), k_J = 3/2 J2 Re^2: where
  J2 = 0 that is 1 / (d_i sqrt(d_i)) exactly, the central field's factor to the last bit.
- Formulation C writes the masses as m_A = M (1 - ratio_B - ratio_D), m_B = M ratio_B,
  m_D = M ratio_D, so the mass-centre identities cancel exactly in the algebra.
- Each output is collected as sum_j k_j * monomial_j: the coefficients k_j depend on the
  parameters only (masses, mu, J2 Re^2, and r0, omega0 of the reduced models) and are computed
  once per parameter set by ``derived_parameters``; the per-state functions take them as the array ``k``.

The same function bodies are written twice: with numpy's ``cos, sin, sqrt`` into
``_generated.py`` (floats and arrays, the environments) and with CasADi's into
``_generated_casadi.py`` (``casadi.SX``/``MX`` expressions, the optimiser and MPC), so no equation
exists in two hand-kept copies.

Run ``python tools/derive_equations.py`` to regenerate; the test suite checks
that the committed files equal a fresh generation.
"""
from __future__ import annotations

import argparse
import functools
import pathlib
import re
import sys

import sympy as sp

OUT = pathlib.Path(__file__).resolve().parents[1] / "tss_gym" / "dynamics" / "_generated.py"
OUT_CASADI = OUT.with_name("_generated_casadi.py")

r, l1, l2 = sp.symbols("r l1 l2", positive=True)  # r > 0: |R_A| (A) or |R_C| (C)
th1, th2 = sp.symbols("theta1 theta2", real=True)
c1, s1, c2, s2 = sp.symbols("c1 s1 c2 s2", real=True)  # cos/sin of theta1, theta2
rd, nud, th1d, th2d, l1d = sp.symbols("r_dot nu_dot theta1_dot theta2_dot l1_dot", real=True)
mA, mB, mD, L, mu = sp.symbols("m_A m_B m_D L mu", positive=True)
r0, w0 = sp.symbols("r0 omega0", positive=True)
# Mass ratios m_B/M and m_D/M of formulation C and the total mass M = m_A + m_B + m_D.
ratio_B, ratio_D, Mtot = sp.symbols("ratio_B ratio_D M", positive=True)
# Earth's J2 (dimensionless) and the equatorial radius Re of its definition, m.
J2, Re = sp.symbols("J2 R_e", nonnegative=True)
G = sp.symbols("g_A g_B g_D", positive=True)  # |R_i|^-3 (1 + 3/2 J2 Re^2 / |R_i|^2) of A, B, D
D_SQ = sp.symbols("d", positive=True)  # a squared distance |R|^2, m^2
#: Potential per unit mass of the central field with the J2 term, in the equatorial plane.
POTENTIAL = -mu / sp.sqrt(D_SQ) - mu * J2 * Re**2 / (2 * D_SQ**sp.Rational(3, 2))
#: The J2 coefficient of the gravity factor g = d^(-3/2) (1 + J2_FACTOR / d).
J2_FACTOR = sp.Rational(3, 2) * J2 * Re**2

COORDS = ["r", "nu", "theta1", "theta2", "l1"]
QD_COORDS = [rd, nud, th1d, th2d, l1d]
PARAMS = [mA, mB, mD, L, mu, ratio_B, ratio_D, r0, w0, J2, Re]
KVEC = sp.IndexedBase("k")


def masses(formulation: str):
    if formulation == "a":
        return [mA, mB, mD]
    return [Mtot * (1 - ratio_B - ratio_D), Mtot * ratio_B, Mtot * ratio_D]


def d_dq(f, q: str):
    """Partial derivative along a generalized coordinate (chain rule through c, s, l2)."""
    if q == "r":
        return f.diff(r)
    if q == "nu":  # cyclic
        return sp.S(0)
    if q == "theta1":
        return c1 * f.diff(s1) - s1 * f.diff(c1)
    if q == "theta2":
        return c2 * f.diff(s2) - s2 * f.diff(c2)
    if q == "l1":
        return f.diff(l1) - f.diff(l2)
    raise ValueError(q)


def trig_reduce(e):
    """Expanded canonical form of a polynomial in (c_k, s_k) modulo s_k^2 + c_k^2 = 1."""
    p = sp.Poly(sp.expand(e), s1, s2)
    out = sp.S(0)
    for (a, b), coeff in p.terms():
        out += (coeff * (1 - c1**2)**(a // 2) * s1**(a % 2)
                * (1 - c2**2)**(b // 2) * s2**(b % 2))
    return sp.expand(out)


def perp(v):
    """Rotate a planar vector by +90 degrees."""
    return sp.Matrix([-v[1], v[0]])


def rotating_frame_positions(formulation: str, cs=(c1, s1, c2, s2), seg2=l2):
    """Positions of A, B, D in the frame rotated by nu (reference point on the x axis)."""
    u1 = sp.Matrix([cs[0], cs[1]])
    u2 = sp.Matrix([cs[2], cs[3]])
    ref = sp.Matrix([r, 0])
    if formulation == "a":
        R_A = ref
    elif formulation == "c":
        R_A = ref - (ratio_B + ratio_D) * l1 * u1 - ratio_D * seg2 * u2
    else:
        raise ValueError(formulation)
    R_B = R_A + l1 * u1
    R_D = R_B + seg2 * u2
    return [R_A, R_B, R_D]


def velocities(positions, deriv):
    """Inertial velocities expressed in the rotating frame."""
    out = []
    for R in positions:
        v = sp.zeros(2, 1)
        for q, qd in zip(["r", "theta1", "theta2", "l1"], [rd, th1d, th2d, l1d]):
            v += R.applyfunc(lambda e: deriv(e, q)) * qd
        v += nud * perp(R)
        out.append(v)
    return out


def gravity_factor(d):
    """g(d) = d^(-3/2) (1 + J2_FACTOR / d): dU/dd = mu/2 g(d) (``POTENTIAL``)."""
    return d**sp.Rational(-3, 2) * (1 + J2_FACTOR / d)


def check_gravity_factor():
    """The per-state factor the generated code evaluates is the potential's derivative."""
    if sp.simplify(POTENTIAL.diff(D_SQ) - mu / 2 * gravity_factor(D_SQ)) != 0:
        raise AssertionError("gravity_factor does not match dPOTENTIAL/dd")


def lagrange_terms(formulation: str):
    """Mass matrix M (5x5), bias h (5) with M q_ddot + h = Q, and the squared distances d_i
    of A, B, D from O, as canonical polynomials (gravity through the symbols
    g_i = gravity_factor(d_i), dV/dq = mu/2 sum m_i g_i dd_i/dq)."""
    check_gravity_factor()
    ms = masses(formulation)
    pos = rotating_frame_positions(formulation)
    vel = velocities(pos, d_dq)
    T = trig_reduce(sum((m * (v.T * v)[0] for m, v in zip(ms, vel)), sp.S(0)) / 2)
    n = len(COORDS)
    # T is a pure quadratic form in q_dot (no explicit time): T = 1/2 q_dot' M q_dot.
    M = sp.Matrix(n, n, lambda i, j: sp.expand(T.diff(QD_COORDS[i]).diff(QD_COORDS[j])))
    p = M * sp.Matrix(QD_COORDS)  # dT/dq_dot
    d = [trig_reduce((R.T * R)[0]) for R in pos]
    h = []
    for i in range(n):
        e = sum((d_dq(p[i], q) * qdk for q, qdk in zip(COORDS, QD_COORDS)), sp.S(0))
        e -= d_dq(T, COORDS[i])
        e += mu / 2 * sum((m * g * d_dq(di, COORDS[i]) for m, g, di in zip(ms, G, d)), sp.S(0))
        h.append(trig_reduce(e))
    return M, h, d


class Coefficients:
    """Parameter-only coefficients, shared by all generated functions: k[0] = L,
    k[1] = 3/2 J2 Re^2 (the gravity factors' J2 term), then k[j]."""

    def __init__(self):
        self.exprs = [L, sp.factor(J2_FACTOR)]
        self.index = {e: j for j, e in enumerate(self.exprs)}

    def symbol(self, expr):
        """k[j] (or -k[j]) standing for the parameter expression ``expr``."""
        expr = sp.factor(expr)
        if expr.is_Number:  # a plain number stays a literal
            return expr
        if expr in self.index:
            return KVEC[self.index[expr]]
        if -expr in self.index:
            return -KVEC[self.index[-expr]]
        self.index[expr] = len(self.exprs)
        self.exprs.append(expr)
        return KVEC[self.index[expr]]


def collect(e, gens, coeffs: Coefficients, param_sub):
    """``e`` as sum_j k[j] * monomial_j in ``gens`` (the state variables)."""
    out = sp.S(0)
    for monom, c in sp.Poly(e, *gens).terms():
        if c.subs(param_sub) == 0:
            continue
        out += coeffs.symbol(c.subs(param_sub)) * sp.Mul(*(g**p for g, p in zip(gens, monom)))
    return out


def _code(e):
    return sp.pycode(e, fully_qualified_modules=False)


def emit_state_function(name, args, header, gravity, outputs, gens, coeffs, param_sub, doc):
    """Source of a per-state function: trig and l2 lines, the gravity factors, then the outputs
    (common subexpressions shared), every parameter combination read from ``k``."""
    lines = [f"def {name}({', '.join(str(a) for a in args)}, k):", f'    """{doc}"""']
    lines += [f"    {lhs} = {rhs}" for lhs, rhs in header]
    if gravity:
        gd = [collect(dv, gens, coeffs, param_sub) for _, dv in gravity]
        repl, red = sp.cse(gd, symbols=sp.numbered_symbols("y"), optimizations="basic")
        lines += [f"    {s} = {_code(v)}" for s, v in repl]
        kj = _code(coeffs.symbol(J2_FACTOR))
        for (g, _), dv in zip(gravity, red):
            dname = "d" + str(g)[1:]
            lines.append(f"    {dname} = {_code(dv)}")
            # gravity_factor(d): no multiply-add for fast-math to contract differently in
            # inlined and stand-alone copies (tests/dynamics/test_numba_cache.py)
            lines.append(f"    {g} = (1 + {kj}/{dname})/({dname}*sqrt({dname}))")
    col = [collect(e, gens, coeffs, param_sub) for e in outputs]
    repl, red = sp.cse(col, symbols=sp.numbered_symbols("x"), optimizations="basic")
    lines += [f"    {s} = {_code(v)}" for s, v in repl]
    lines.append(f"    return ({', '.join(_code(e) for e in red)},)")
    return "\n".join(lines) + "\n"


def emit_plain(name, args, outputs, doc):
    """Python source of a function computing ``outputs`` with common subexpressions."""
    repl, reduced = sp.cse(outputs, symbols=sp.numbered_symbols("x"), optimizations="basic")
    lines = [f"def {name}({', '.join(str(a) for a in args)}):", f'    """{doc}"""']
    for sym, expr in repl:
        lines.append(f"    {sym} = {_code(expr)}")
    lines.append(f"    return ({', '.join(_code(e) for e in reduced)},)")
    return "\n".join(lines) + "\n"


def emit_derived(coeffs: Coefficients):
    """``derived_parameters``: the array k of every per-state function, from the parameters."""
    repl, red = sp.cse(coeffs.exprs, symbols=sp.numbered_symbols("x"), optimizations="basic")
    lines = [f"def derived_parameters({', '.join(str(a) for a in PARAMS)}):",
             '    """Parameter combinations k of the per-state functions (k[0] = L,\n'
             '    k[1] = 3/2 J2 R_e^2), computed once per parameter set; r0, omega0: the reduced\n'
             '    models\' reference circle; J2, R_e: the Earth\'s J2 and the radius it refers to."""',
             f"    {Mtot} = {mA} + {mB} + {mD}"]
    lines += [f"    {s} = {_code(v)}" for s, v in repl]
    lines.append(f"    return ({', '.join(_code(e) for e in red)},)")
    return "\n".join(lines) + "\n"


def kinematics_outputs(f):
    """Rotating-frame positions and inertial velocities (x, y per mass), in the angles."""
    cs = (sp.cos(th1), sp.sin(th1), sp.cos(th2), sp.sin(th2))
    pos = rotating_frame_positions(f, cs, L - l1)

    def deriv(e, q):
        return {"r": e.diff(r), "theta1": e.diff(th1), "theta2": e.diff(th2),
                "l1": e.diff(l1)}[q]
    vel = velocities(pos, deriv)
    return [c for R in pos for c in R] + [c for v in vel for c in v]


@functools.lru_cache(maxsize=1)
def _bodies() -> tuple[int, str]:
    """(number of derived parameters, source of every function), backend-free: the bodies call
    only ``cos``, ``sin``, ``sqrt`` and arithmetic, so they run on floats, numpy arrays or
    CasADi symbols alike."""
    parts = []
    coeffs = Coefficients()
    free = [2, 3, 4]  # theta1, theta2, l1 rows/cols of the reduced models
    trig = [("c1", "cos(theta1)"), ("s1", "sin(theta1)"), ("c2", "cos(theta2)"),
            ("s2", "sin(theta2)"), ("l2", "k[0] - l1")]
    rates = [th1d, th2d, l1d]
    for f in ("a", "c"):
        M, h, d = lagrange_terms(f)
        upper = [M[i, j] for i in range(5) for j in range(i, 5)]
        gens = [r, rd, nud, l1, l2, c1, s1, c2, s2] + rates + list(G)
        gravity = [(g, dv) for g, dv in zip(G, d)]
        parts.append("\n" + emit_state_function(
            f"full_terms_{f}", [r, th1, th2, l1, rd, nud, th1d, th2d, l1d],
            trig, gravity, upper + h, gens, coeffs, {},
            f"Formulation {f.upper()}: upper triangle of M (15) then h (5); nu is cyclic."))
        sub = {r: r0, rd: 0, nud: w0}
        upper_red = [M[i, j].subs(sub) for a, i in enumerate(free) for j in free[a:]]
        h_red = [sp.expand(h[i].subs(sub)) for i in free]
        d_red = [sp.expand(dv.subs(sub)) for dv in d]
        # A distance that is a parameter (|R_A| = r0 in formulation A) is folded into k.
        gconst = {g: gravity_factor(dv) for g, dv in zip(G, d_red)
                  if not dv.free_symbols - set(PARAMS)}
        gravity = [(g, dv) for g, dv in zip(G, d_red) if g not in gconst]
        gens = [l1, l2, c1, s1, c2, s2] + rates + [g for g, _ in gravity]
        parts.append("\n" + emit_state_function(
            f"reduced_terms_{f}", [th1, th2, l1, th1d, th2d, l1d],
            trig, gravity, upper_red + h_red, gens, coeffs, gconst,
            f"Formulation {f.upper()} on the circle r = r0, nu = omega0 t: rows/cols "
            "(theta1, theta2, l1) of M (upper 6) then h (3)."))
        parts.append("\n" + emit_plain(
            f"kinematics_{f}", [r, th1, th2, l1, rd, nud, th1d, th2d, l1d, mA, mB, mD, L, ratio_B, ratio_D],
            kinematics_outputs(f),
            f"Formulation {f.upper()}: positions of A, B, D (x, y each) then velocities, "
            "in the frame rotated by nu."))
    return len(coeffs.exprs), "\n" + emit_derived(coeffs) + "".join(parts)


_GRAVITY_LINE = re.compile(r"^    (g_\w+) = \(1 \+ (k\[\d+\])/(d_\w+)\)/\(\3\*sqrt\(\3\)\)$",
                           re.MULTILINE)


def central_field_branch(body: str) -> str:
    """The gravity factors with the central field's branch: ``1/(d sqrt(d))`` where k_J = 0
    (the default J2 = 0), the same bits as ``(1 + 0/d)/(d sqrt(d))`` without its division and
    addition. Numeric backends only: a symbolic k_J (CasADi) has no truth value."""
    return _GRAVITY_LINE.sub(
        r"    \1 = 1/(\3*sqrt(\3)) if \2 == 0.0 else (1 + \2/\3)/(\3*sqrt(\3))", body)


def generate() -> str:
    """The full text of ``_generated.py`` (numpy)."""
    n_derived, body = _bodies()
    body = central_field_branch(body)
    head = (
        '"""GENERATED by tools/derive_equations.py from the Lagrangian: do not edit.\n\n'
        "Every function works elementwise on floats or numpy arrays of one shape (a batch).\n"
        "Mass matrices are returned as their upper triangle, row by row. The ``full_terms_*`` and\n"
        "``reduced_terms_*`` functions take ``k = derived_parameters(...)`` (an array or tuple) after\n"
        "the state. Gravity: ``d_i = |R_i|^2``, ``g_i = d_i^(-3/2) (1 + 3/2 J2 R_e^2 / d_i)``\n"
        "(the central field with its J2 term in the equatorial plane).\n"
        '"""\n'
        "from numpy import cos, sin, sqrt  # noqa: F401\n\n"
        f"#: Length of ``derived_parameters``'s tuple.\nN_DERIVED = {n_derived}\n\n")
    return head + body


def generate_casadi() -> str:
    """The full text of ``_generated_casadi.py``: the same functions on CasADi symbols."""
    n_derived, body = _bodies()
    head = (
        '"""GENERATED by tools/derive_equations.py from the Lagrangian: do not edit.\n\n'
        "The functions of ``_generated.py`` (the same bodies) with CasADi's ``cos``, ``sin``, ``sqrt``:\n"
        "every argument may be a float or a ``casadi.SX``/``MX`` scalar expression, and ``k`` a tuple\n"
        "of floats (``equations.parameter_args(params)[7]``) or a symbolic vector of length ``N_DERIVED``\n"
        "(``derived_parameters`` of symbolic parameters). Mass matrices come as their upper\n"
        "triangle, row by row.\n"
        '"""\n'
        "from casadi import cos, sin, sqrt  # noqa: F401\n\n"
        f"#: Length of ``derived_parameters``'s tuple.\nN_DERIVED = {n_derived}\n\n")
    return head + body


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="exit 1 if the committed file is stale")
    args = ap.parse_args(argv)
    outputs = {OUT: generate(), OUT_CASADI: generate_casadi()}
    if args.check:
        stale = [p for p, text in outputs.items() if not p.exists() or p.read_text() != text]
        for p in stale:
            print(f"{p} is stale: run tools/derive_equations.py")
        if not stale:
            print("up to date")
        return 1 if stale else 0
    for p, text in outputs.items():
        p.write_text(text)
        print(f"wrote {p}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
