"""No class in shared/ grows past about 250 lines or 20 methods without saying why in its docstring."""

from __future__ import annotations

import ast
from pathlib import Path

SHARED = Path(__file__).resolve().parents[2] / "shared"
MAX_LINES = 250
MAX_METHODS = 20
REASON_MARK = "Size:"  # the docstring sentence that explains a larger class


def oversized_classes(root: Path) -> list[str]:
    """Return 'file: Class (lines, methods)' for each class over the limits with no written reason."""
    out = []
    for path in sorted(root.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if not isinstance(node, ast.ClassDef):
                continue
            lines = node.end_lineno - node.lineno + 1
            methods = sum(isinstance(b, ast.FunctionDef | ast.AsyncFunctionDef) for b in node.body)
            big = lines > MAX_LINES or methods > MAX_METHODS
            if big and REASON_MARK not in (ast.get_docstring(node) or ""):
                out.append(f"{path.relative_to(root.parent)}: {node.name} ({lines} lines, {methods} methods)")
    return out


def test_no_unexplained_large_class_in_shared():
    assert oversized_classes(SHARED) == []


def test_the_check_finds_a_large_class(tmp_path):
    body = "\n".join(f"    def m{i}(self):\n        return {i}\n" for i in range(MAX_METHODS + 1))
    (tmp_path / "pkg").mkdir()
    (tmp_path / "pkg" / "big.py").write_text(f'class Big:\n    """A class."""\n\n{body}')
    (found,) = oversized_classes(tmp_path / "pkg")
    assert found.startswith("pkg/big.py: Big (") and found.endswith(f"{MAX_METHODS + 1} methods)")
    (tmp_path / "pkg" / "big.py").write_text(f'class Big:\n    """A class. Size: a reason."""\n\n{body}')
    assert oversized_classes(tmp_path / "pkg") == []
