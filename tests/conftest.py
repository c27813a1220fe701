"""Fixtures shared across the test suite."""

import textwrap
from pathlib import Path

import pytest


@pytest.fixture
def make_distribution(tmp_path):
    """Return a factory writing a throwaway installed distribution into ``tmp_path``.

    ``make(name, version, entry_points={"ep": "module:object"}, modules={"module": "source"})``
    creates ``<name>-<version>.dist-info`` with METADATA and entry_points.txt plus the modules, so
    importlib.metadata sees a real distribution once ``tmp_path`` is on the path.
    """

    def make(name: str, version: str, entry_points: dict[str, str], modules: dict[str, str]) -> Path:
        dist_info = tmp_path / f"{name.replace('-', '_')}-{version}.dist-info"
        dist_info.mkdir()
        (dist_info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: {version}\n")
        lines = ["[cdadt]"] + [f"{key} = {value}" for key, value in entry_points.items()]
        (dist_info / "entry_points.txt").write_text("\n".join(lines) + "\n")
        for module, source in modules.items():
            (tmp_path / f"{module}.py").write_text(textwrap.dedent(source))
        return tmp_path

    return make
