"""The documentation refers to things that exist: file paths, relative links and their anchors,
module and function names; every public name has a docstring (the API reference is generated
from them); nothing cites a file outside the repository."""

from __future__ import annotations

import importlib
import importlib.util
import re
import tomllib
import typing
import unicodedata
from pathlib import Path
from types import ModuleType

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
#: Markdown read by people: the README, the repository's own pages and the site's pages
MARKDOWN = sorted(
    [ROOT / "README.md", ROOT / "CONTRIBUTING.md", ROOT / "CHANGELOG.md", *DOCS.rglob("*.md")]
)
#: executed pages: tutorials (jupytext percent format) and gallery scripts
SCRIPTS = sorted([*DOCS.glob("tutorials/*.py"), *DOCS.glob("gallery/*.py")])
TEXTS = MARKDOWN + SCRIPTS

PATH = re.compile(r"(?<![\w/.-])((?:src|tests|benchmarks|docs|\.ci)/[\w./-]*\w)")
BARE_PATH = re.compile(r"(?<![\w/.-])(drillstring/[\w/]+\.(?:py|toml))")
LINK = re.compile(r"\]\(([^)\s]+)\)")
DOTTED = re.compile(r"(?<![\w.])(drillstring(?:\.\w+)+)")
FROM_IMPORT = re.compile(r"^\s*from (drillstring[\w.]*) import ([\w, ]+)", re.MULTILINE)


def _hooks() -> ModuleType:
    spec = importlib.util.spec_from_file_location("docs_hooks_site", DOCS / "hooks" / "site.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _generated() -> set[Path]:
    """Pages the site's hooks generate at build time: the gallery and the API reference."""
    hooks = _hooks()
    return {
        DOCS / "gallery" / "index.md",
        *(DOCS / hooks._api_page(module) for module in hooks.public_modules()),
    }


def _slug(heading: str) -> str:
    """The anchor MkDocs (Python-Markdown's toc) gives a heading."""
    text = re.sub(r"[`*_]", "", heading.strip())
    text = unicodedata.normalize("NFKD", text).encode("ascii", "ignore").decode("ascii")
    text = re.sub(r"[^\w\s-]", "", text).strip().lower()
    return re.sub(r"[-\s]+", "-", text)


def _anchors(path: Path) -> set[str]:
    text = re.sub(r"```.*?```", "", path.read_text(), flags=re.DOTALL)
    return {_slug(m.group(1)) for m in re.finditer(r"^#{1,6} (.+?)\s*$", text, re.MULTILINE)}


def _relative(path: Path) -> str:
    return str(path.relative_to(ROOT))


def _resolve(name: str) -> object:
    """The object a dotted name `drillstring.a.b.c` refers to (module prefix + attributes)."""
    parts = name.split(".")
    for cut in range(len(parts), 0, -1):
        try:
            value: object = importlib.import_module(".".join(parts[:cut]))
        except ModuleNotFoundError:
            continue
        for attr in parts[cut:]:
            value = getattr(value, attr)
        return value
    raise ModuleNotFoundError(name)


@pytest.mark.parametrize("path", TEXTS, ids=_relative)
def test_paths_in_docs_exist(path: Path) -> None:
    text = path.read_text()
    missing = [
        p for p in PATH.findall(text) if "*" not in p and not (ROOT / p.rstrip(".")).exists()
    ]
    assert not missing, f"{_relative(path)} names paths that do not exist: {missing}"
    bare = BARE_PATH.findall(text)
    assert not bare, f"{_relative(path)}: write paths from the repository root (src/...): {bare}"


@pytest.mark.parametrize("path", MARKDOWN, ids=_relative)
def test_relative_links_and_anchors_exist(path: Path) -> None:
    broken = []
    generated = _generated()
    for target in LINK.findall(path.read_text()):
        if re.match(r"[a-z]+:", target):  # http:, https:, mailto:
            continue
        file, _, anchor = target.partition("#")
        linked = (path.parent / file).resolve() if file else path
        if linked in generated and not anchor:
            continue
        if not linked.exists() or (
            anchor and linked.suffix == ".md" and anchor not in _anchors(linked)
        ):
            broken.append(target)
    assert not broken, f"{_relative(path)} has broken links: {broken}"


@pytest.mark.parametrize("path", sorted(DOCS.glob("tutorials/*.py")), ids=_relative)
def test_tutorial_links_point_to_site_pages(path: Path) -> None:
    """Tutorials are rendered at tutorials/NAME/, and their links are site URLs."""
    broken = []
    for target in LINK.findall(path.read_text()):
        if re.match(r"[a-z]+:", target):
            continue
        url, _, anchor = target.partition("#")
        page = (Path("/tutorials") / path.stem / url).resolve().relative_to("/")
        candidates = [DOCS / f"{page}.md", DOCS / page / "index.md", DOCS / f"{page}.py"]
        found = next((c for c in candidates if c.exists()), None)
        if found is None or (anchor and found.suffix == ".md" and anchor not in _anchors(found)):
            broken.append(target)
    assert not broken, f"{_relative(path)} has broken links: {broken}"


@pytest.mark.parametrize("path", [t for t in TEXTS if t.name != "CHANGELOG.md"], ids=_relative)
def test_module_and_function_names_in_docs_exist(path: Path) -> None:
    """(The changelog names former modules on purpose.)"""
    text = path.read_text()
    unknown = []
    for name in sorted(set(DOTTED.findall(text))):
        try:
            _resolve(name)
        except (ImportError, AttributeError):
            unknown.append(name)
    for module, names in FROM_IMPORT.findall(text):
        for attr in (n.strip() for n in names.split(",") if n.strip()):
            try:
                _resolve(f"{module}.{attr}")
            except (ImportError, AttributeError):
                unknown.append(f"{module}.{attr}")
    assert not unknown, f"{_relative(path)} names what does not exist: {unknown}"


def test_nothing_cites_files_outside_the_repository() -> None:
    files = [*TEXTS, *(ROOT / "src").rglob("*.py"), *(ROOT / "src").rglob("*.toml")]
    citing = [_relative(f) for f in files if re.search(r"\bSPEC\b", f.read_text())]
    assert not citing, f"these cite the specification file instead of docs/theory.md: {citing}"


def test_every_public_name_has_a_docstring() -> None:
    assert _hooks().undocumented() == []


def test_api_reference_covers_every_public_module() -> None:
    """Every module of the package is in the API reference unless it is private, the command
    line or the compiled kernel; new modules join without a change to the docs."""
    hooks = _hooks()
    modules = hooks.public_modules()
    assert "drillstring" in modules and "drillstring.simulation.runner" in modules
    assert not [m for m in modules if "._" in m or m.startswith(hooks.NOT_API)]
    page = hooks.api_page("drillstring")
    root = importlib.import_module("drillstring")
    assert all(f"[`{name}`]" in page for name in root.__all__)


def test_citation_names_this_version_and_the_paper() -> None:
    citation = (ROOT / "CITATION.cff").read_text()
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    version = re.search(r"^version:\s*(\S+)", citation, re.MULTILINE)
    assert version is not None and version.group(1) == project["version"]
    assert "Nonlinear Dynamics" in citation and "volume: 98" in citation


def test_package_pyproject_and_changelog_name_one_version() -> None:
    """`drillstring.__version__`, pyproject.toml and the CHANGELOG's newest heading agree: a
    development version X.Y.Z.devN heads the CHANGELOG as "X.Y.Z (unreleased)", a release
    X.Y.Z as "X.Y.Z" (the version a user's `drillstring --version` prints is the one the
    changes are listed under)."""
    from drillstring import __version__

    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert __version__ == project["version"]
    heading = re.search(r"^## (\S+)(.*)$", (ROOT / "CHANGELOG.md").read_text(), re.MULTILINE)
    assert heading is not None
    version = re.fullmatch(r"(\d+\.\d+\.\d+)(\.dev\d+)?", __version__)
    assert version is not None
    release, dev = version.groups()
    assert heading.group(1) == release
    assert (heading.group(2).strip() == "(unreleased)") == (dev is not None)


def test_gallery_shows_every_figure_type() -> None:
    """Every plotting function that returns a figure is used by a gallery script (functions
    returning something else, e.g. a list of drawers of figures drawn elsewhere, are not figure
    types)."""
    from matplotlib.figure import Figure

    gallery = "\n".join(p.read_text() for p in DOCS.glob("gallery/*.py"))
    hooks = _hooks()
    drawers = []
    for name in hooks.public_modules():
        if not name.startswith("drillstring.plotting."):
            continue
        module = importlib.import_module(name)
        for attr, value in vars(module).items():
            if (
                callable(value)
                and getattr(value, "__module__", None) == name
                and not attr.startswith("_")
                and typing.get_type_hints(value).get("return") is Figure
            ):
                drawers.append(attr)
    assert "time_response" in drawers and "growth_rate_map" in drawers
    missing = [d for d in drawers if d not in gallery]
    assert not missing, f"figures without a gallery script in docs/gallery/: {missing}"


def test_sections_of_theory_cited_by_the_code_exist() -> None:
    """The code cites docs/theory.md by section number (§N or §N.M); each must be a heading."""
    headings = set(
        re.findall(r"^#{2,3} (\d+(?:\.\d+)?)\.? ", (DOCS / "theory.md").read_text(), re.MULTILINE)
    )
    cited = {}
    for file in [
        *(ROOT / "src").rglob("*.py"),
        *(ROOT / "src").rglob("*.toml"),
        *(ROOT / "tests").glob("*.py"),
    ]:
        for section in re.findall(r"theory\.md,? §(\d+(?:\.\d+)?)", file.read_text()):
            cited.setdefault(section, _relative(file))
    assert cited, "the code cites docs/theory.md by section"
    missing = {s: f for s, f in cited.items() if s not in headings}
    assert not missing, f"sections cited but not in docs/theory.md: {missing}"


@pytest.mark.slow
@pytest.mark.parametrize(
    "path", [p for p in MARKDOWN if "```python" in p.read_text()], ids=_relative
)
def test_python_examples_in_docs_run(
    path: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Every ```python block of a page runs, in order, in one namespace (minutes: slow)."""
    monkeypatch.chdir(tmp_path)
    namespace: dict[str, object] = {}
    for block in re.findall(r"```python\n(.*?)```", path.read_text(), re.DOTALL):
        exec(compile(block, f"{_relative(path)} example", "exec"), namespace)
