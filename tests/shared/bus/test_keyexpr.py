"""Key-expression validation and matching, Zenoh semantics."""

import pytest

from shared.bus.keyexpr import (
    KeyExprError,
    is_concrete,
    key_expr_matches,
    key_exprs_intersect,
    validate_key,
    validate_key_expr,
)

MATCHES = [
    ("a/b/c", "a/b/c", True),
    ("a/b/c", "a/b", False),
    ("a/b", "a/b/c", False),
    ("a/*/c", "a/b/c", True),
    ("a/*/c", "a/c", False),
    ("a/*", "a/b/c", False),
    ("a/*", "a/b", True),
    ("*", "a", True),
    ("*", "a/b", False),
    ("a/**", "a", True),
    ("a/**", "a/b", True),
    ("a/**", "a/b/c/d", True),
    ("a/**", "ab/c", False),
    ("**", "x/y/z", True),
    ("**", "x", True),
    ("a/**/c", "a/c", True),
    ("a/**/c", "a/b/c", True),
    ("a/**/c", "a/b/d/c", True),
    ("a/**/c", "a/b/d", False),
    ("a/*/**", "a", False),
    ("a/*/**", "a/b", True),
    ("a/*/**", "a/b/c", True),
    ("**/state", "octofleet/f/robot/r1/state", True),
    ("octofleet/f/robot/*/state", "octofleet/f/robot/r1/state", True),
    ("octofleet/f/robot/*/state", "octofleet/f/robot/r1/cloud", False),
    ("octofleet/*/alive/**", "octofleet/f/alive/robot/r1", True),
    ("server/map.bt", "server/map.bt", True),
    ("server/map.bt", "server/mapxbt", False),
]


@pytest.mark.parametrize(("expr", "key", "expected"), MATCHES)
def test_matches_table(expr, key, expected):
    assert key_expr_matches(expr, key) is expected


INTERSECTS = [
    ("a/*", "*/b", True),
    ("a/*", "b/*", False),
    ("a/**", "**/z", True),
    ("a/**", "b/**", False),
    ("a/*/c", "a/**", True),
    ("a/*/c", "**/d", False),
    ("**", "**", True),
    ("a/*/*", "a/**", True),
    ("a/*/*", "a/*", False),
    ("*/**", "a", True),
    ("a/**/b", "a/*", True),
    ("a/**/b/c", "a/c", False),
]


@pytest.mark.parametrize(("a", "b", "expected"), INTERSECTS)
def test_intersect_table_is_symmetric(a, b, expected):
    assert key_exprs_intersect(a, b) is expected
    assert key_exprs_intersect(b, a) is expected


@pytest.mark.parametrize(
    "bad", ["", "/a", "a/", "a//b", "a/b*", "a/*b", "a/#", "a/?", "a/$*", "@/x", "a/**/**", "a/**/*", 3]
)
def test_invalid_expressions_rejected(bad):
    with pytest.raises(KeyExprError):
        validate_key_expr(bad)


def test_concrete_keys():
    assert is_concrete("a/b")
    assert not is_concrete("a/*")
    assert validate_key("a/b") == "a/b"
    with pytest.raises(KeyExprError):
        validate_key("a/**")
    with pytest.raises(KeyExprError):
        key_expr_matches("a/*", "a/*")


def test_agrees_with_zenoh_canon_form():
    zenoh = pytest.importorskip("zenoh")
    for expr in ["a/*/**", "a/b", "**", "a/**/b", "x/map.bt"]:
        assert str(zenoh.KeyExpr(validate_key_expr(expr))) == expr
    for bad in ["a/**/*", "a/**/**", "a//b", "a/b*", "a/#"]:
        with pytest.raises(zenoh.ZError):
            zenoh.KeyExpr(bad)
