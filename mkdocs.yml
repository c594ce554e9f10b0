# The documentation site: `pip install ".[docs]"` then `mkdocs build --strict` (what
# scripts/test.sh runs; `bash scripts/docs.sh` does the same). The hooks execute the tutorials
# and add the root Markdown files (README as the home page, ARCHITECTURE, BENCHMARKS, CHANGELOG).
site_name: ditsmpc
site_description: Discrete-time integral terminal sliding mode predictive control (Xu, Sui and Xu, Sensors 2025) for robot manipulators
repo_name: ditsmpc
docs_dir: docs
site_dir: site
# Plain .html pages, so the built site also works from the file system (file://, offline).
use_directory_urls: false
strict: true
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
  nav:
    omitted_files: warn
    not_found: warn
    absolute_links: warn
exclude_docs: |
  tutorials/*.py
  tutorials/*.c
hooks:
  - scripts/mkdocs_hooks.py

theme:
  name: material
  # No web fonts: the site must not reach a CDN when viewed (system fonts instead).
  font: false
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight
    - toc.follow
  palette:
    - scheme: default
      primary: indigo

extra_css:
  - stylesheets/extra.css

plugins:
  - search
  - autorefs
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [python]
          options:
            extensions:
              - scripts/griffe_new_as_init.py:NewAsInit
            docstring_style: numpy
            # Read the stub `_core.pyi`, never the compiled module: the reference is the same
            # whether or not a build sits in python/ditsmpc.
            allow_inspection: false
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            show_signature_annotations: true
            separate_signature: true
            line_length: 88
            signature_crossrefs: true
            members_order: source
            show_if_no_docstring: false
            filters: ["!^_", "^__init__$"]
            heading_level: 2
            merge_init_into_class: true
            show_symbol_type_heading: true
            show_symbol_type_toc: true

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.details
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true
      dedent_subsections: true

nav:
  - Home: index.md
  - Tutorials:
      - Quick start: tutorials/quickstart.md
      - Reproducing the paper: tutorials/reproduce.md
      - A robustness study: tutorials/robustness.md
      - A controller in your own loop: tutorials/own_loop.md
      - Your own robot from a URDF: tutorials/urdf.md
      - Disturbance observers: tutorials/observers.md
      - Torque limits inside the QP: tutorials/constraints.md
      - Embedding in C: tutorials/embedding_c.md
  - API reference:
      - api/index.md
      - Controller: api/controller.md
      - Plants: api/plants.md
      - Scenarios and references: api/scenario.md
      - simulate: api/simulate.md
      - monte_carlo, sweep, store: api/batch.md
      - Functions and registries: api/functions.md
      - Robots: api/robots.md
      - Errors: api/errors.md
  - Reports and guides:
      - Reproduction report: REPRODUCTION.md
      - Presets and keywords: PRESETS.md
      - Multi-DOF study: MULTI_DOF.md
      - Multi-DOF study, full table: multi_dof_table.md
      - Disturbance observers: OBSERVERS.md
      - Disturbance observers, full table: observers_table.md
      - Disturbance observers, PUMA 560 table: observers_puma_table.md
      - Constrained DITSMPC: CONSTRAINTS.md
      - Constrained DITSMPC, full table: constraints_table.md
      - Constrained DITSMPC, PUMA 560 table: constraints_puma560_table.md
      - Flexible joints (compliance): COMPLIANCE.md
      - Flexible joints, full table: compliance_table.md
      - Hydraulic arm, full table: hydraulic_table.md
      - Hydraulic arm on Arm2, full table: hydraulic_arm2_table.md
      - Hydraulic arm, DITSMC and ADITSMC: hydraulic_pendulum_ditsmc_aditsmc_table.md
      - Hydraulic arm on Arm2, DITSMC and ADITSMC: hydraulic_arm2_ditsmc_aditsmc_table.md
      - Flexible joints, DITSMC and ADITSMC: compliance_ditsmc_aditsmc_table.md
      - The study store: STORE.md
      - Embedding (C, C++): EMBEDDING.md
      - Seeds in SIMD lanes (design, status): SIMD.md
      - Benchmarks: BENCHMARKS.md
      - Architecture: ARCHITECTURE.md
      - Changelog: CHANGELOG.md
