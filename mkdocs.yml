site_name: mprc
site_description: Model, design, simulate and deploy multiple phase-shift resonant controllers for PMSM servo drives
docs_dir: docs
strict: true
# the generators and their helpers are the build's, not pages; the examples' outputs are read by gen_examples.py
exclude_docs: |
  *.py
  __pycache__/
  /examples/outputs/*.json

theme:
  name: material
  features:
    - navigation.sections
    - navigation.indexes
    - content.code.copy
    - search.highlight

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.details

plugins:
  - search
  - gen-files:
      scripts:
        - docs/gen_cli.py
        - docs/gen_config.py
        - docs/gen_c.py
        - docs/gen_api.py
        - docs/gen_examples.py
  - literate-nav:
      nav_file: SUMMARY.md
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: false
            show_root_toc_entry: false
            members_order: source
            filters: ["!^_"]
            heading_level: 2
            show_if_no_docstring: false

nav:
  - Home: index.md
  - User guide:
      - Your own servo, step by step: guide/walkthrough.md
      - Reproduce the paper: guide/reproduce.md
      - Simulate: guide/simulate.md
      - Design a bank: guide/design.md
      - Sweeps and Monte Carlo: guide/sweeps.md
      - Compare methods: guide/compare.md
      - Export C: guide/export-c.md
      - Export an FMU: guide/export-fmu.md
      - Check on a target: guide/target.md
      - Analyze measurements: guide/analyze.md
      - Identify a rig, design from it: guide/identify.md
      - Calibrate a feedforward table: guide/calibrate.md
  - The model and the loop:
      - The model and what it relies on: model.md
      - The loop's structure: loop-structure.md
  - Reference:
      - Configuration: reference/config.md
      - Command line: reference/cli.md
      - Python API: reference/api/
      - C library: reference/c/
  - Examples: examples/
  - Results:
      - The paper's reproduction: results/reproduction.md
      - The comparison of methods: results/comparison.md
      - The robustness study: results/robustness.md
      - The controller's cost: results/cost.md
  - Development: development.md
