"""Every registered theorem check, on every space it names, with its negative control.

A check passes when its measured figure meets its bound *and* its negative control (which
breaks one hypothesis or the discretization) is caught by the same criterion.  The statistical
family (``theorems.registry``): the per-test level is the family-wise rate over the number of
(statistical check, space) pairs registered, every check that decides by a random test is in it,
and each reports the p-value and effect size of its test and of its control.
"""

from __future__ import annotations

import inspect
import types

import pytest

from theorems.registry import FAMILY_ALPHA, REGISTRY, alpha, load_all, run_check, select

PAIRS = select(include_slow=True)
#: names whose use in a check's code means that it decides by a random test
STATISTICAL_MARKERS = ("chi2_outcome", "chi2_test", "alpha()", "slope_test", "stats.", "sampling_floor", "kstest")


#: (check, space) pairs whose dense long-time solves on the nilmanifold's check grid (2401 nodes)
#: take 13-75 s each; they run with ``-m slow``, and in CI through the book's check report, which
#: runs every registered pair and which .ci/run requires to be all passed with controls caught
HEAVY_IN_PYTEST = {(key, "nilmanifold") for key in (
    "thm:stablin/gap", "thm:origbnd/lower-bound", "prop:monprop/moneq1", "opprop1hol/positive", "thm:poslo/lower-bound",
    "rmk:noexp/jacobian-kernel", "opprop1hol/contraction", "thm:stablin/rate", "thm:global-existence/picard-contraction",
    "thm:stablin/decay", "thm:L1-lyapunov/factor-2")}


def _param(check, space):
    slow = check.slow or (check.key, space) in HEAVY_IN_PYTEST
    marks = [pytest.mark.theorem] + ([pytest.mark.slow] if slow else [])
    return pytest.param(check, space, id=f"{check.key}@{space}", marks=marks)


@pytest.mark.parametrize("check,space", [_param(c, s) for c, s in PAIRS])
def test_check(check, space):
    rec = run_check(check, space)
    assert rec.error is None, rec.error
    assert rec.passed, f"{check.key} on {space}: measured {rec.measured} vs bound {rec.bound} ({check.sense}); {rec.details}"
    nc = rec.negative_control
    assert nc["error"] is None, nc["error"]
    assert nc["caught"], f"negative control '{nc['name']}' not caught: measured {nc['measured']} vs bound {nc['bound']}"
    if check.statistical:
        power = rec.details["power"]
        assert power["alpha"] == alpha()
        assert power["p_value"] is not None and power["effect_size"] is not None
        assert power["control_p_value"] is not None and power["control_effect_size"] is not None
        if "p-value" in check.quantity:  # the measured figure is the test's p-value, at level alpha
            assert rec.bound == alpha() and rec.measured == power["p_value"]


def test_alpha_is_the_family_rate_over_the_registered_statistical_pairs():
    """alpha() = FAMILY_ALPHA / #(statistical check, space) pairs, slow ones included (Bonferroni)."""
    load_all()
    n = sum(len(c.space_names()) for c in REGISTRY.values() if c.statistical)
    assert FAMILY_ALPHA == 1e-3
    assert n == 38  # the two grid-against-particles transient checks added 4 pairs
    assert alpha() == FAMILY_ALPHA / n == pytest.approx(2.631578947368421e-05, rel=1e-15)


def _code(fn, module, seen=None) -> str:
    """The source of ``fn`` and of the functions of its module that it calls (recursively)."""
    seen = set() if seen is None else seen
    if fn in seen:
        return ""
    seen.add(fn)
    out = inspect.getsource(fn)
    for name in fn.__code__.co_names:
        g = getattr(module, name, None)
        if isinstance(g, types.FunctionType) and g.__module__ == module.__name__:
            out += _code(g, module, seen)
    return out


def test_every_check_deciding_by_a_random_test_is_statistical():
    load_all()
    for check in REGISTRY.values():
        module = inspect.getmodule(check.run)
        uses = any(m in _code(check.run, module) for m in STATISTICAL_MARKERS)
        assert uses == check.statistical, (f"{check.key}: uses a random test: {uses}, registered statistical="
                                           f"{check.statistical}")


def test_a_long_time_run_is_extended_only_while_its_contraction_can_reach_the_tolerance():
    """The stopping rule of the long-time limit checks (theorems.semilinear_inputs.long_time_check):
    a run keeps doubling its horizon while contracting by its last ratio per doubling could still
    bring it below the tolerance in the doublings left."""
    from theorems.semilinear_inputs import hopeless_extension

    tol = 0.05
    assert hopeless_extension(0.2, 0.2, 2, tol)  # stalled (the control, a target of mass 0.8)
    assert not hopeless_extension(0.4, 0.2, 2, tol)  # halves per doubling: 0.2 -> 0.05, just there
    assert hopeless_extension(0.4, 0.2, 1, tol)  # one doubling left: 0.1 > 0.05
    assert not hopeless_extension(0.2, 0.0, 0, tol)  # a run that reached 0 is done, not hopeless
    assert not hopeless_extension(0.09, 0.06, 3, tol)  # 0.06 * (2/3)^3 = 0.018
