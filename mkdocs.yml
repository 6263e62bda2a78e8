site_name: symid
site_description: Analytic models of robot dynamics from small data sets
docs_dir: docs
site_dir: site
strict: true

theme:
  name: material
  font: false          # no web fonts: the site loads nothing from other hosts
  features:
    - navigation.tabs
    - navigation.sections
    - navigation.top
    - navigation.footer
    - content.code.copy
    - search.highlight
  palette:
    - scheme: default
      primary: indigo
      toggle:
        icon: material/brightness-7
        name: Dark mode
    - scheme: slate
      primary: indigo
      toggle:
        icon: material/brightness-4
        name: Light mode

exclude_docs: |
  _ext/

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

markdown_extensions:
  - admonition
  - attr_list
  - def_list
  - footnotes
  - tables
  - toc:
      permalink: true
  - pymdownx.details
  - pymdownx.highlight:
      anchor_linenums: true
  - pymdownx.inlinehilite
  - pymdownx.superfences

plugins:
  - search
  - autorefs
  - mkdocs-jupyter:
      include: ["tutorials/*.py"]
      execute: !ENV [SYMID_DOCS_EXECUTE, true]
      allow_errors: false
      include_source: true
      show_input: true
      kernel_name: python3
      cache: false
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: ["."]
          options:
            docstring_style: numpy
            extensions:
              - docs/_ext/griffe_symid.py
            filters: public
            members_order: alphabetical
            group_by_category: true
            show_root_heading: true
            show_root_full_path: true
            show_object_full_path: false
            show_symbol_type_heading: true
            show_symbol_type_toc: true
            show_signature_annotations: true
            separate_signature: true
            signature_crossrefs: true
            merge_init_into_class: true
            show_source: false
            show_if_no_docstring: false
            inherited_members: true
            docstring_section_style: table
            heading_level: 2

nav:
  - Home: index.md
  - User guide:
      - Installation: guide/install.md
      - Quick start: guide/quickstart.md
      - Engines and the front: guide/engines.md
      - Dynamic models: guide/dynamic-models.md
      - Prior knowledge: guide/prior-knowledge.md
      - Sample selection: guide/sample-selection.md
      - Control: guide/control.md
      - State estimation: guide/state-estimation.md
      - Experiments and the run store: guide/experiments.md
      - Command line: guide/cli.md
  - Tutorials:
      - tutorials/index.md
      - Fit an equation: tutorials/fit_an_equation.py
      - A state-space model: tutorials/state_space_model.py
      - Swing-up on a learned model: tutorials/swing_up.py
  - API reference:
      - api/index.md
      - symid: api/symid.md
      - symid.sr: api/sr.md
      - symid.dynamics: api/dynamics.md
      - symid.data: api/data.md
      - symid.prior: api/prior.md
      - symid.sampling: api/sampling.md
      - symid.control: api/control.md
      - symid.mbrl: api/mbrl.md
      - symid.estimation: api/estimation.md
      - symid.systems: api/systems.md
      - symid.experiments: api/experiments.md
      - symid.baselines: api/baselines.md
      - symid.expr: api/expr.md
      - symid.metrics: api/metrics.md
      - symid.learners: api/learners.md
      - symid.integrate: api/integrate.md
  - Design: design.md
