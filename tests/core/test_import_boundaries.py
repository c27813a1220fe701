"""Static import boundaries: who may import OpenMDAO, OpenConcept, optvl and JAX."""

import ast
import subprocess
import sys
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


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT / "core").with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _type_checking_only(tree: ast.AST) -> set[int]:
    """The ids of the nodes under ``if TYPE_CHECKING:``: imports for annotations, never run."""
    skipped = set()
    for node in ast.walk(tree):
        test = getattr(node, "test", None)
        if isinstance(node, ast.If) and (
            (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING")
            or (isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")
        ):
            skipped.update(id(child) for statement in node.body for child in ast.walk(statement))
    return skipped


def import_graph() -> dict[str, set[str]]:
    """Module -> the cdadt modules it imports at run time (anywhere in it, lazy imports included)."""
    modules = {module_name(path): path for path in sources("core/cdadt")}
    graph = {}
    for name, path in modules.items():
        targets = set()
        tree = ast.parse(path.read_text(), filename=str(path))
        annotations_only = _type_checking_only(tree)
        for node in ast.walk(tree):
            if id(node) in annotations_only:
                continue
            if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                # ``from package import module`` imports the module; ``from module import name`` the module.
                targets.update(
                    f"{node.module}.{alias.name}" if f"{node.module}.{alias.name}" in modules else node.module
                    for alias in node.names
                )
            elif isinstance(node, ast.Import):
                targets.update(alias.name for alias in node.names)
        graph[name] = {target for target in targets if target in modules and target != name}
    return graph


def circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    found = []

    def visit(module: str) -> None:
        index[module] = low[module] = len(index)
        stack.append(module)
        for target in graph[module]:
            if target not in index:
                visit(target)
                low[module] = min(low[module], low[target])
            elif target in stack:
                low[module] = min(low[module], index[target])
        if low[module] == index[module]:
            component = []
            while not component or component[-1] != module:
                component.append(stack.pop())
            if len(component) > 1:
                found.append(sorted(component))

    for module in graph:
        if module not in index:
            visit(module)
    return found


@pytest.mark.slow
@pytest.mark.parametrize("package", ["cdadt.models", "cdadt.adapter", "cdadt.conformance", "cdadt.cli", "cdadt.cases"])
def test_no_modules_import_each_other_in_a_circle(package):
    inside = {module: targets for module, targets in import_graph().items() if module.startswith(package)}
    assert circles({module: targets & set(inside) for module, targets in inside.items()}) == []


def test_the_circle_finder_finds_a_circle():
    assert circles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


PLUGIN_ENGINES = {
    "plugins/cdadt-openavl": {"optvl"},
    "plugins/cdadt-oas": {"openaerostruct", "openmdao"},
    "plugins/cdadt-buildup": set(),
}


@pytest.mark.parametrize(
    "path",
    [path for directory in PLUGIN_ENGINES for path in sources(directory)],
    ids=lambda p: str(p.relative_to(ROOT)),
)
def test_a_plugin_imports_its_own_engine_only(path):
    directory = "/".join(path.relative_to(ROOT).parts[:2])
    assert not (imported_roots(path) & (ENGINES | {"openaerostruct"})) - PLUGIN_ENGINES[directory]


def _engines_loaded_after(code: str) -> list[str]:
    probe = f"import sys\n{code}\nprint(' '.join(sorted({{m.split('.')[0] for m in sys.modules}} & {{*sys.argv[1:]}})))"
    engines = sorted(ENGINES | {"openaerostruct", "scipy", "matplotlib"})
    completed = subprocess.run(
        [sys.executable, "-c", probe, *engines], capture_output=True, text=True, timeout=300, check=True
    )
    return completed.stdout.split()


FIND_AND_BUILD = """
from cdadt.models import TrapezoidalPlanform
from cdadt.plugins import get_model, installed_models
wing = TrapezoidalPlanform(124.6, 9.45, 25.0, 0.159)
for record in installed_models():
    model = record.model_class.configured()
    built = model.build(planform=wing, span_efficiency=0.8, zero_lift_drag=0.02, workspace=model.new_workspace())
get_model("vortex_lattice+korn_wave")
"""


def test_finding_configuring_and_building_a_model_imports_no_engine():
    assert _engines_loaded_after(FIND_AND_BUILD) == []


@pytest.mark.slow
def test_evaluating_the_lattice_does_import_its_engine_so_the_check_can_fail():
    evaluate = FIND_AND_BUILD + (
        "from cdadt.models import FlightCondition\n"
        "model = get_model('vortex_lattice')\n"
        "built = model.build(planform=wing, span_efficiency=0.8, zero_lift_drag=0.02)\n"
        "built.coefficients(FlightCondition(CL=0.5, mach=0.5), wing)\n"
    )
    assert "optvl" in _engines_loaded_after(evaluate)
