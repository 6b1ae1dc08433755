"""The layering of the package: no module imports a layer above its own (module docstrings of
the subpackages state what each may import)."""

from __future__ import annotations

import ast
import pathlib

import drillstring

PACKAGE = pathlib.Path(drillstring.__file__).parent

#: layer rank of each top-level part of the package; a module may import only ranks <= its own
RANKS = {
    "_version": 0,
    "errors": 0,
    "interrupt": 0,
    "reporting": 0,
    "tomlfile": 0,
    "physics": 1,
    "laws": 1.5,
    "numerics": 2,
    "simulation": 3,
    "studies": 4,
    "stability": 5,
    "plotting": 6,
    "paper": 7,
    "cli": 8,
    "__init__": 9,
}


def _part(module: str) -> str:
    """Top-level part of a dotted module name inside drillstring ("drillstring.a.b" -> "a")."""
    return module.split(".")[1] if "." in module else "__init__"


def _imports(path: pathlib.Path) -> list[str]:
    """Absolute names of the drillstring modules that ``path`` imports (relative ones
    resolved)."""
    relative = path.relative_to(PACKAGE.parent).with_suffix("")
    package = list(relative.parts[:-1])  # the package holding the module, or the package itself
    names = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names += [a.name for a in node.names if a.name.startswith("drillstring")]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - node.level + 1]
                names.append(".".join(base + ([node.module] if node.module else [])))
            elif node.module and node.module.startswith("drillstring"):
                names.append(node.module)
    return [n for n in names if n.startswith("drillstring.")]


def test_every_subpackage_documents_its_layer():
    for init in PACKAGE.glob("*/__init__.py"):
        doc = ast.get_docstring(ast.parse(init.read_text()))
        assert doc and "import" in doc, f"{init} must say what it may import"
        assert init.parent.name in RANKS, f"{init.parent.name} has no layer rank"


def test_no_module_imports_a_layer_above_its_own():
    violations = []
    for path in PACKAGE.rglob("*.py"):
        own = path.relative_to(PACKAGE).parts[0].removesuffix(".py")
        if own not in RANKS:
            violations.append(f"{path}: part '{own}' has no layer rank")
            continue
        for name in _imports(path):
            target = _part(name)
            if RANKS.get(target, 99) > RANKS[own]:
                violations.append(f"{path.relative_to(PACKAGE)} imports {name}")
    assert not violations, "\n".join(violations)


def test_the_rule_catches_an_upward_import(tmp_path):
    """The checker itself: an import of the CLI from the physics layer is found."""
    fake = PACKAGE / "physics" / "_upward_probe.py"
    fake.write_text("from drillstring.cli.main import main\n")
    try:
        found = [n for n in _imports(fake) if RANKS[_part(n)] > RANKS["physics"]]
    finally:
        fake.unlink()
    assert found == ["drillstring.cli.main"]


def test_the_package_root_declares_exactly_its_lazy_names():
    """The root imports its public names lazily (PEP 562); its literal `__all__` and the
    TYPE_CHECKING imports, which linters and type checkers read, name the same modules."""
    lazy = drillstring._PUBLIC
    assert sorted(drillstring.__all__) == sorted({"InputError", "__version__", *lazy})
    tree = ast.parse((PACKAGE / "__init__.py").read_text())
    checked = [
        node
        for node in tree.body
        if isinstance(node, ast.If)
        and isinstance(node.test, ast.Name)
        and node.test.id == "TYPE_CHECKING"
    ]
    assert len(checked) == 1
    declared = {
        alias.name: node.module
        for node in checked[0].body
        if isinstance(node, ast.ImportFrom)
        for alias in node.names
        if alias.asname == alias.name
    }
    assert declared == lazy
    assert all(getattr(drillstring, name) is not None for name in lazy)
