"""Zenoh key-expression syntax and matching, for the in-memory bus and for validating keys before use.

Chunks are separated by ``/``; ``*`` matches exactly one chunk and ``**`` matches zero or more chunks.
The subset supported here is what the fleet uses: no ``$*`` sub-chunk wildcards and no ``@`` verbatim chunks.
Expressions must be in Zenoh canon form (``**/*`` is written ``*/**``, ``**/**`` is written ``**``), which is
also what ``zenoh.KeyExpr`` accepts.
"""

from __future__ import annotations

from functools import lru_cache

_FORBIDDEN_CHARS = frozenset("#?$")
_WILD = frozenset({"*", "**"})


class KeyExprError(ValueError):
    """A string is not a valid (supported, canonical) key expression."""


@lru_cache(maxsize=16384)
def validate_key_expr(expr: str) -> str:
    """Return ``expr`` unchanged if it is a valid canonical key expression, else raise KeyExprError."""
    if not isinstance(expr, str) or not expr:
        raise KeyExprError(f"key expression must be a non-empty string: {expr!r}")
    chunks = expr.split("/")
    for i, chunk in enumerate(chunks):
        _check_chunk(expr, chunk)
        if chunk == "**" and i + 1 < len(chunks) and chunks[i + 1] in _WILD:
            raise KeyExprError(f"non-canonical key expression (write */** or **): {expr!r}")
    return expr


def _check_chunk(expr: str, chunk: str) -> None:
    """Raise KeyExprError if one chunk of ``expr`` is not allowed."""
    if not chunk:
        raise KeyExprError(f"empty chunk, leading or trailing slash in {expr!r}")
    if _FORBIDDEN_CHARS.intersection(chunk):
        raise KeyExprError(f"forbidden character (#, ?, $) in {expr!r}")
    if chunk.startswith("@"):
        raise KeyExprError(f"verbatim @-chunks are not supported: {expr!r}")
    if "*" in chunk and chunk not in _WILD:
        raise KeyExprError(f"'*' must be a whole chunk ('*' or '**') in {expr!r}")


def is_concrete(expr: str) -> bool:
    """Return True if the valid key expression contains no wildcard."""
    return "*" not in expr


def validate_key(key: str) -> str:
    """Return ``key`` if it is a valid concrete key (no wildcards), else raise KeyExprError."""
    validate_key_expr(key)
    if not is_concrete(key):
        raise KeyExprError(f"a concrete key may not contain wildcards: {key!r}")
    return key


def key_expr_matches(expr: str, key: str) -> bool:
    """Return True if the concrete ``key`` belongs to the set denoted by ``expr``."""
    validate_key(key)
    return key_exprs_intersect(expr, key)


@lru_cache(maxsize=16384)
def key_exprs_intersect(a: str, b: str) -> bool:
    """Return True if some concrete key matches both ``a`` and ``b`` (memoised: it runs on every put)."""
    validate_key_expr(a)
    validate_key_expr(b)
    return _intersect(tuple(a.split("/")), tuple(b.split("/")))


@lru_cache(maxsize=4096)
def _intersect(a: tuple[str, ...], b: tuple[str, ...]) -> bool:
    """Chunk-wise intersection of two validated expressions (memoised)."""
    memo: dict[tuple[int, int], bool] = {}

    def go(i: int, j: int) -> bool:
        if (i, j) in memo:
            return memo[(i, j)]
        memo[(i, j)] = result = _step(i, j)
        return result

    def _step(i: int, j: int) -> bool:
        if i < len(a) and a[i] == "**":
            return go(i + 1, j) or (j < len(b) and go(i, j + 1))
        if j < len(b) and b[j] == "**":
            return go(i, j + 1) or (i < len(a) and go(i + 1, j))
        if i == len(a) or j == len(b):
            return i == len(a) and j == len(b)
        return (a[i] == b[j] or a[i] == "*" or b[j] == "*") and go(i + 1, j + 1)

    return go(0, 0)
