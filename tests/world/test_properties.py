"""Property tests: learning curves are positive and never rise; param checks."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from world.operators import ExponentialCurve, LogCurve, PowerCurve

pos = st.floats(0.5, 500.0)
rate = st.floats(0.01, 3.0)
k = st.integers(1, 10_000)


@given(a=st.floats(-50.0, 0.0), b=pos, floor=pos, k=k)
@settings(max_examples=200, deadline=None)
def test_log_curve(a, b, floor, k):
    c = LogCurve(family="log", a=a, b=b, floor=floor)
    assert c(k) > 0 and c(k + 1) <= c(k) and c(k) >= floor


@given(first=pos, frac=st.floats(0.0, 1.0), r=rate, k=k)
@settings(max_examples=200, deadline=None)
def test_power_and_exponential_curves(first, frac, r, k):
    asym = max(1e-3, first * frac)
    for cls, fam in ((PowerCurve, "power"), (ExponentialCurve, "exponential")):
        c = cls(family=fam, first=first, asymptote=asym, rate=r)
        assert abs(c(1) - first) < 1e-9 * first
        assert asym - 1e-9 <= c(k + 1) <= c(k) + 1e-12
