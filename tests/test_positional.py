"""No function in src/ takes more than 8 positional parameters (``self``/``cls`` not counted):
a longer signature is keyword-only past its first few parameters (``*,``) or, for a numba
kernel, takes named tuples of arrays (docs/design/architecture.md, "Kernels"). An AST walk over
every module; the exceptions are listed by name, each with its reason, and an exception that no
longer needs to be one fails the test too, so the list only shrinks."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "uvms"
LIMIT = 8

# none left: the contact and step path takes named tuples too (its point, state, load and steps)
EXCEPTIONS: dict[tuple[str, str], str] = {}


def _positional(fn: ast.FunctionDef | ast.AsyncFunctionDef) -> int:
    names = [a.arg for a in fn.args.posonlyargs + fn.args.args]
    if names and names[0] in ("self", "cls"):
        names = names[1:]
    return len(names)


def _long_signatures() -> dict[tuple[str, str], int]:
    found = {}
    for path in sorted(SRC.rglob("*.py")):
        rel = path.relative_to(SRC).as_posix()
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), filename=str(path))):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and _positional(node) > LIMIT:
                found[(rel, node.name)] = _positional(node)
    return found


def test_no_function_takes_more_than_eight_positional_parameters():
    offenders = {k: n for k, n in _long_signatures().items() if k not in EXCEPTIONS}
    assert not offenders, (
        f"functions with more than {LIMIT} positional parameters (make the rest keyword-only with `*,`, "
        f"or pass a kernel named tuples): {offenders}"
    )


def test_every_exception_is_still_needed():
    stale = sorted(set(EXCEPTIONS) - set(_long_signatures()))
    assert not stale, f"no longer over the limit (or gone): remove from EXCEPTIONS: {stale}"


@pytest.mark.parametrize(
    "source, expect",
    [
        ("def f(a, b, c, d, e, f, g, h): pass", 8),
        ("def f(a, b, c, d, e, f, g, h, i): pass", 9),
        ("def f(a, b, c, *, d, e, f, g, h, i, j): pass", 3),
        ("def f(a, b, /, c, d, e, f, g, h, i): pass", 9),
        ("class C:\n    def m(self, a, b, c, d, e, f, g, h): pass", 8),
    ],
)
def test_the_count(source, expect):
    """Keyword-only parameters do not count, positional-only ones do, ``self`` does not."""
    fn = next(n for n in ast.walk(ast.parse(source)) if isinstance(n, ast.FunctionDef))
    assert _positional(fn) == expect
