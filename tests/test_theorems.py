"""Every registered theorem check, on every space it names, with its negative control.

A check passes when its measured figure meets its bound *and* its negative control (which
breaks one hypothesis or the discretization) is caught by the same criterion.
"""

from __future__ import annotations

import pytest

from theorems.registry import run_check, select

PAIRS = select(include_slow=True)


def _param(check, space):
    marks = [pytest.mark.theorem] + ([pytest.mark.slow] if check.slow else [])
    return pytest.param(check, space, id=f"{check.key}@{space}", marks=marks)


@pytest.mark.parametrize("check,space", [_param(c, s) for c, s in PAIRS])
def test_check(check, space):
    rec = run_check(check, space)
    assert rec.error is None, rec.error
    assert rec.passed, f"{check.key} on {space}: measured {rec.measured} vs bound {rec.bound} ({check.sense}); {rec.details}"
    nc = rec.negative_control
    assert nc["error"] is None, nc["error"]
    assert nc["caught"], f"negative control '{nc['name']}' not caught: measured {nc['measured']} vs bound {nc['bound']}"
