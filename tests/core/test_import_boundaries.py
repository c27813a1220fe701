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
