"""Static import boundaries: who may import OpenMDAO, OpenConcept, optvl and JAX."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
ENGINES = {"openmdao", "openconcept", "optvl", "jax", "jaxlib", "openavl"}


def imported_roots(path: Path) -> set[str]:
    roots = set()
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            roots.update(alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            roots.add(node.module.split(".")[0])
    return roots


def sources(directory: str) -> list[Path]:
    return sorted((ROOT / directory).rglob("*.py"))


@pytest.mark.parametrize("path", sources("core/cdadt"), ids=lambda p: str(p.relative_to(ROOT)))
def test_only_the_adapter_imports_openmdao_or_openconcept(path):
    allowed = {"openmdao", "openconcept"} if "adapter" in path.relative_to(ROOT / "core/cdadt").parts else set()
    assert not (imported_roots(path) & ENGINES) - allowed


@pytest.mark.parametrize("path", sources("plugins/cdadt-polar"), ids=lambda p: str(p.relative_to(ROOT)))
def test_the_polar_plugin_imports_no_engine(path):
    assert not imported_roots(path) & ENGINES


def cdadt_imports(path: Path) -> set[str]:
    """Every ``cdadt.*`` module ``path`` imports at run time, at module level or inside a function.

    Imports under ``if TYPE_CHECKING:`` are for annotations only and never run.
    """
    tree = ast.parse(path.read_text(), filename=str(path))
    typing_only = {
        id(child)
        for node in ast.walk(tree)
        if isinstance(node, ast.If) and getattr(node.test, "id", None) == "TYPE_CHECKING"
        for child in ast.walk(node)
    }
    names = set()
    for node in ast.walk(tree):
        if id(node) in typing_only:
            continue
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0 and node.module.startswith("cdadt."):
            names.add(node.module)
        elif isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names if alias.name.startswith("cdadt."))
    return names


def test_the_case_modules_import_one_another_without_a_circle():
    # A circle hidden in a function-level import is still a circle: the import graph must be a DAG.
    modules = {f"cdadt.cases.{path.stem}": path for path in sources("core/cdadt/cases") if path.stem != "__init__"}
    graph = {name: {other for other in cdadt_imports(path) if other in modules} for name, path in modules.items()}
    state: dict[str, str] = {}

    def visit(name: str, trail: tuple[str, ...]) -> None:
        state[name] = "open"
        for other in graph[name]:
            assert state.get(other) != "open", f"import circle: {' -> '.join((*trail, name, other))}"
            if other not in state:
                visit(other, (*trail, name))
        state[name] = "done"

    for name in graph:
        if name not in state:
            visit(name, ())
