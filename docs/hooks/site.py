"""MkDocs hooks of the documentation site (mkdocs.yml `hooks:`).

* `on_config`: fails the build when a public name has no docstring (`undocumented`), adds the
  API reference to the navigation (one page per module of `public_modules`) and the rigs page
  when docs/rigs.md exists.
* `on_files`: generates the API pages (mkdocstrings `::: module`) and the gallery: every script
  docs/gallery/*.py is executed in one namespace (later scripts may use the results of earlier
  ones), its figure `fig` is written as PNG, and docs/gallery/index.md shows each figure with the
  code that made it.

`public_modules` and `undocumented` are also used by tests/test_docs.py.
"""

from __future__ import annotations

import ast
import importlib
import inspect
import io
import pkgutil
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"
GALLERY = DOCS / "gallery"

#: module prefixes left out of the API reference: the command line (documented by `--help` and
#: the user guide) and the compiled kernel (numba functions, documented in docs/theory.md §4)
NOT_API = ("drillstring.cli", "drillstring.numerics.kernel")


def public_modules() -> list[str]:
    """Every module of the package whose name has no part starting with "_", less `NOT_API`."""
    package = importlib.import_module("drillstring")
    names = [
        "drillstring",
        *sorted(info.name for info in pkgutil.walk_packages(package.__path__, "drillstring.")),
    ]
    return [
        name
        for name in names
        if not any(part.startswith("_") for part in name.split("."))
        and not name.startswith(NOT_API)
    ]


def _public_names(module: Any) -> list[str]:
    """`__all__`, or else the functions and classes the module defines without a leading "_"."""
    if hasattr(module, "__all__"):
        return list(module.__all__)
    return [
        name
        for name, value in vars(module).items()
        if not name.startswith("_")
        and (inspect.isfunction(value) or inspect.isclass(value))
        and getattr(value, "__module__", None) == module.__name__
    ]


def _has_doc(value: Any) -> bool:
    doc = inspect.getdoc(value) or ""
    # a dataclass without a docstring gets its signature as __doc__
    return bool(doc.strip()) and not (
        inspect.isclass(value) and doc.startswith(f"{value.__name__}(")
    )


def undocumented() -> list[str]:
    """Public names without a docstring: every public module, every function and class it
    exports, and the public methods and properties of the classes in `drillstring.__all__`."""
    missing = []
    for name in public_modules():
        module = importlib.import_module(name)
        if not _has_doc(module):
            missing.append(name)
        for attr in _public_names(module):
            value = getattr(module, attr)
            if (inspect.isfunction(value) or inspect.isclass(value)) and not _has_doc(value):
                missing.append(f"{name}.{attr}")
    root = importlib.import_module("drillstring")
    for attr in root.__all__:
        cls = getattr(root, attr)
        if not inspect.isclass(cls):
            continue
        for member, value in vars(cls).items():
            function = value.fget if isinstance(value, property) else value
            if (
                not member.startswith("_")
                and inspect.isfunction(function)
                and not _has_doc(function)
            ):
                missing.append(f"drillstring.{attr}.{member}")
    return sorted(set(missing))


def _api_page(module: str) -> str:
    return f"api/{module.removeprefix('drillstring').strip('.') or 'index'}.md"


def _assigns(module: str, name: str) -> bool:
    """True if the source of ``module`` assigns ``name`` at its top level."""
    source = inspect.getsource(importlib.import_module(module))
    for node in ast.parse(source).body:
        targets = (
            node.targets
            if isinstance(node, ast.Assign)
            else [node.target]
            if isinstance(node, ast.AnnAssign)
            else []
        )
        if any(isinstance(target, ast.Name) and target.id == name for target in targets):
            return True
    return False


def _defining_module(package: str, name: str, value: Any) -> str:
    """Name of the module that defines ``value``, exported by ``package`` as ``name``:
    functions and classes know it, constants are found where their name is assigned."""
    if inspect.isfunction(inspect.unwrap(value)) or inspect.isclass(value):
        return str(value.__module__)
    return next(
        (
            module
            for module in public_modules()
            if module.startswith(package + ".") and _assigns(module, name)
        ),
        package,
    )


def api_page(module: str) -> str:
    """Markdown of a module's API page. A package's page has its docstring and a table of the
    names it re-exports, each linked to where it is documented (no duplicate entries); a
    module's page documents its members."""
    value = importlib.import_module(module)
    if not hasattr(value, "__path__"):
        return f"# `{module}`\n\n::: {module}\n"
    lines = [
        f"# `{module}`\n",
        f"::: {module}",
        "    options:",
        "      members: false",
        "      show_root_heading: false\n",
    ]
    names = list(getattr(value, "__all__", ()))
    if names:
        lines += ["| name | documented in |", "|---|---|"]
        for name in names:
            obj = getattr(value, name)
            where = _defining_module(module, name, obj)
            target = (
                f"{where}.{name}"
                if where != module
                and (inspect.isfunction(inspect.unwrap(obj)) or inspect.isclass(obj))
                else where
            )
            lines.append(f"| [`{name}`][{target}] | `{where}` |")
    children = [
        m
        for m in public_modules()
        if m.startswith(module + ".") and "." not in m[len(module) + 1 :]
    ]
    if children:
        lines += ["", "Modules: " + ", ".join(f"[`{m}`][{m}]" for m in children) + "."]
    return "\n".join(lines) + "\n"


def on_config(config: Any) -> Any:
    from mkdocs.exceptions import PluginError

    missing = undocumented()
    if missing:
        raise PluginError(
            "public names without a docstring (the API reference would omit "
            "them): " + ", ".join(missing)
        )
    nav = config["nav"]
    api = [{name: _api_page(name)} for name in public_modules()]
    at = next(i for i, entry in enumerate(nav) if "Changelog" in entry)
    nav.insert(at, {"API reference": api})
    if (DOCS / "rigs.md").exists():
        guide = next(entry for entry in nav if "User guide" in entry)["User guide"]
        guide.append({"Rigs": "rigs.md"})
    return config


def _gallery_entry(path: Path) -> tuple[str, str, str]:
    """(title, description, code) of a gallery script: its docstring's first line, the rest of
    the docstring, and the code after it."""
    source = path.read_text()
    tree = ast.parse(source)
    doc = ast.get_docstring(tree) or path.stem
    body_start = tree.body[1].lineno - 1 if len(tree.body) > 1 else len(source.splitlines())
    code = "\n".join(source.splitlines()[body_start:]).strip()
    title, _, description = doc.partition("\n")
    return title.strip(), description.strip(), code


def gallery() -> dict[str, str | bytes]:
    """Execute every docs/gallery/*.py in order; return the page and the PNG files by path."""
    import matplotlib.pyplot as plt

    namespace: dict[str, Any] = {"__name__": "gallery"}
    pages = [
        "# Gallery\n",
        "Every kind of figure drillstring draws, with the code that made it, on reduced "
        "sizes (small grids, short runs). The scripts run in order in one session, so a "
        "later one may use the results of an earlier one. The figures are made when the "
        "site is built, from the code shown.\n",
    ]
    files: dict[str, str | bytes] = {}
    for path in sorted(GALLERY.glob("*.py")):
        title, description, code = _gallery_entry(path)
        start = time.perf_counter()
        exec(compile(path.read_text(), str(path), "exec"), namespace)
        fig = namespace.pop("fig", None)
        if fig is None:
            raise RuntimeError(f"{path} does not define the figure `fig`")
        image = io.BytesIO()
        fig.savefig(image, format="png", dpi=72)
        plt.close(fig)
        files[f"gallery/{path.stem}.png"] = image.getvalue()
        pages.append(
            f"## {title}\n\n{description}\n\n![{title}]({path.stem}.png)\n\n"
            f"```python\n{code}\n```\n\n*Made in {time.perf_counter() - start:.1f} s "
            f"when the site was built (`docs/gallery/{path.name}`).*\n"
        )
    files["gallery/index.md"] = "\n".join(pages)
    return files


def on_files(files: Any, config: Any) -> Any:
    from mkdocs.structure.files import File

    for module in public_modules():
        files.append(File.generated(config, _api_page(module), content=api_page(module)))
    for path, content in gallery().items():
        files.append(File.generated(config, path, content=content))
    return files
