# Documentation site: `mkdocs build --strict` (CI) or `mkdocs serve` (local preview).
# The hooks generate the API reference (the user API, api/) and the developer reference (every
# public module, dev/), the gallery (executes
# docs/gallery/*.py) and check that every public name has a docstring; mkdocs-jupyter executes
# the tutorials (docs/tutorials/*.py, jupytext percent format; DRILLSTRING_DOCS_EXECUTE=false skips
# running them, for a quick preview). DRILLSTRING_DOCS_QUICK=1 selects
# the tutorials' reduced sizes (CI). The build needs no network; MathJax is loaded by the
# reader's browser.
site_name: drillstring
site_description: Coupled axial-torsional drill-string dynamics with set-valued laws and the anti-stall tool (Wildemans et al. 2019)
docs_dir: docs
site_dir: site
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight
  palette:
    - scheme: default

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Tutorials:
      - Your first drill-string simulation: tutorials/first_simulation.py
      - Does the anti-stall tool help in my well?: tutorials/anti_stall_tool.py
      - Is steady drilling stable here?: tutorials/stability.py
      - AST or soft-speed?: tutorials/ast_or_soft_speed.py
  - User guide:
      - Models and force laws: guide/models.md
      - Studies, the store and Dask: studies.md
      - Stability maps: stability.md
      - "Operations: schedules and formations": schedules.md
      # hooks/site.py adds "Rigs: rigs.md" here when docs/rigs.md exists
  - Gallery: gallery/index.md
  - Theory: theory.md
  - Reproduction of the paper: reproduction.md
  - Performance: performance.md
  # hooks/site.py adds "API reference" (the user API) and "Developer reference" (every public
  # module) here
  - Changelog: changelog.md
  - Contributing: contributing.md

exclude_docs: |
  /hooks/
  /gallery/*.py

hooks:
  - docs/hooks/site.py

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true

extra_css:
  - stylesheets/extra.css

extra_javascript:
  - javascripts/mathjax.js
  - https://unpkg.com/mathjax@3/es5/tex-mml-chtml.js

plugins:
  - search
  - mkdocs-jupyter:
      include: ["tutorials/*.py"]
      execute: !ENV [DRILLSTRING_DOCS_EXECUTE, true]  # false: a quick preview without running them
      allow_errors: false
      cache: false
      include_source: true
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: numpy  # "Parameters", "Returns", "Raises" sections as tables
            docstring_section_style: table
            show_if_no_docstring: false
            filters: ["!^_"]
            members_order: source
            show_root_heading: true
            show_source: false
            show_signature_annotations: true
            separate_signature: true  # formatted by ruff (the docs extra) at line_length
            line_length: 80
            signature_crossrefs: true
            show_symbol_type_heading: true
            show_symbol_type_toc: true
            merge_init_into_class: true
            heading_level: 2
