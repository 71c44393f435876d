site_name: uvms
site_description: Simulator and force/motion controllers for lightweight underwater vehicle-manipulator systems
site_dir: site
docs_dir: docs
strict: true
# docs/results holds the reproduction's outputs (report, tables, figures); pages link into it
exclude_docs: |
  results/**/*.csv
  results/**/*.json
  results/**/*.yaml
hooks:
  - tools/docs_pages.py
theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight
markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.arithmatex
  - pymdownx.details
  - pymdownx.highlight
  - pymdownx.superfences:
      custom_fences:
        - name: mermaid
          class: mermaid
          format: !!python/name:pymdownx.superfences.fence_code_format
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: numpy
            show_signature_annotations: true
            separate_signature: true
            members_order: source
            filters: ["!^_"]
            merge_init_into_class: true
            show_if_no_docstring: true
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
nav:
  - Home: index.md
  - Guides:
      - Conventions: conventions.md
      - The model: model.md
      - Model files: model-files.md
      - The reach-and-push scenario: scenario.md
      - Episodes and tasks: tasks.md
      - Sweeps and caches: sweeps.md
      - Gain tuning: tuning.md
      - The benchmark: benchmark.md
      - Controllers: controllers.md
      - Control in depth: control.md
      - Contact: contact.md
      - "The sea: surface, waves, currents": sea.md
      - Sensing: sensing.md
      - Environments: environments.md
      - Animation: animation.md
      - Validation: validation.md
  - Reference:
      - Command line: reference/cli.md
      - Scenario keys: reference/scenario-keys.md
      - Model-file keys: reference/model-file-keys.md
      - API: reference/api/index.md
  - Design:
      - Architecture: design/architecture.md
      - "Controllers: measurements": design/2026-12-25-controllers.md
      - "Planned trajectories: measurements": design/2026-12-25-planned-trajectories.md
      - "Speed: measurements": design/2026-12-25-speed.md
      - "A tether on the pool rig": design/2026-12-25-tether.md
      - "Contact-aided navigation: measurements": design/2026-12-25-contact-navigation.md
      - "Holding in contact: measurements": design/2026-12-25-hold-in-contact.md
      - "Whole-body contact: measurements": design/2026-12-25-whole-body-contact.md
      - "The sensing study at sea: measurements": design/2026-12-25-sensing-at-sea.md
  - Results:
      - The reproduction: results/report.md
      - Table 1: results/table1.md
      - Under real sensing: results/sensing/sensing.md
      - Sensing tables: results/sensing/tables.md
      - Sensing tables at sea: results/sensing/sea_tables.md
      - Benchmark: results/benchmark/results.md
      - Replay: results/validation/replay/report.md
      - Replay (published parameters): results/validation/replay-published/report.md
      - Identification: results/validation/identify/report.md
  - Sources: sources.md
  - Changelog: changelog.md
