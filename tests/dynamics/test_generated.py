"""The committed ``tss_gym/dynamics/_generated.py`` (numpy) and ``_generated_casadi.py`` (CasADi) are
exactly what ``tools/derive_equations.py`` generates from the Lagrangian now (a few seconds of sympy
on one core), and both carry the same function bodies."""
import importlib.util
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
GENERATOR = ROOT / "tools" / "derive_equations.py"
GENERATED = ROOT / "tss_gym" / "dynamics" / "_generated.py"
GENERATED_CASADI = ROOT / "tss_gym" / "dynamics" / "_generated_casadi.py"
FUNCTIONS = ("derived_parameters", "full_terms_a", "full_terms_c", "reduced_terms_a",
             "reduced_terms_c", "kinematics_a", "kinematics_c")


@pytest.fixture(scope="module")
def gen():
    pytest.importorskip("sympy")
    spec = importlib.util.spec_from_file_location("derive_equations", GENERATOR)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_committed_equations_match_a_fresh_generation(gen):
    assert gen.OUT.resolve() == GENERATED.resolve()
    fresh = gen.generate()
    committed = GENERATED.read_text()
    assert fresh == committed, (
        "tss_gym/dynamics/_generated.py is stale: run .venv/bin/python tools/derive_equations.py")
    # and the module is the one the package imports
    from tss_gym.dynamics import _generated
    assert pathlib.Path(_generated.__file__).resolve() == GENERATED.resolve()
    for name in FUNCTIONS:
        assert f"def {name}(" in committed


def test_committed_casadi_equations_match_a_fresh_generation(gen):
    assert gen.OUT_CASADI.resolve() == GENERATED_CASADI.resolve()
    committed = GENERATED_CASADI.read_text()
    assert gen.generate_casadi() == committed, (
        "tss_gym/dynamics/_generated_casadi.py is stale: run .venv/bin/python tools/derive_equations.py")
    # the same functions, body for body: only the header (docstring, imports) differs, and the
    # numpy bodies' central-field branch of the gravity factors (a symbolic k_J has no truth value)
    numpy_text = GENERATED.read_text()
    body = numpy_text[numpy_text.index("#: Length"):]
    assert gen.central_field_branch(committed).endswith(body)
    # g of A, B, D in the full models; B, D (A on the circle, folded into k) and A, B, D reduced
    assert body.count(" if k[1] == 0.0 else ") == 3 + 3 + 2 + 3
    assert "from casadi import cos, sin, sqrt" in committed


@pytest.mark.parametrize("j2", [0.0, 1.0826e-3])
def test_central_field_branch_gives_the_general_forms_bits(j2):
    """The numpy bodies (with the J2 = 0 branch) and the general bodies of the CasADi file run on
    numpy floats agree bit for bit, with and without J2."""
    import numpy as np

    from tss_gym import TSSParams
    from tss_gym.dynamics import _generated
    from tss_gym.dynamics.equations import parameter_args

    general = {"cos": np.cos, "sin": np.sin, "sqrt": np.sqrt}
    text = GENERATED_CASADI.read_text()
    exec(compile(text[text.index("#: Length"):], str(GENERATED_CASADI), "exec"), general)
    k = parameter_args(TSSParams(j2=j2))[7]
    assert (k[1] == 0.0) == (j2 == 0.0)
    rng = np.random.default_rng(3)
    n = 2000
    th1, th2 = rng.uniform(-np.pi, np.pi, (2, n))
    l1 = rng.uniform(0.05, 0.95, n) * k[0]
    rates = rng.normal(0.0, 1e-3, (3, n))
    r = 7.0e6 + rng.uniform(-1e5, 1e5, n)
    for f in ("a", "c"):
        red = f"reduced_terms_{f}"
        full = f"full_terms_{f}"
        for got, want in (
                (getattr(_generated, red)(th1, th2, l1, *rates, k),
                 general[red](th1, th2, l1, *rates, k)),
                (getattr(_generated, full)(r, th1, th2, l1, rates[0], 1.1e-3, *rates, k),
                 general[full](r, th1, th2, l1, rates[0], 1.1e-3, *rates, k))):
            for g, w in zip(got, want):
                np.testing.assert_array_equal(np.broadcast_to(g, (n,)), np.broadcast_to(w, (n,)))
