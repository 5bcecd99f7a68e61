site_name: MAJPPO on JSBSim
site_description: Cooperative fixed-wing UAV formation flight through obstacles, multi-agent joint PPO on JSBSim
docs_dir: docs
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
  palette:
    - scheme: default
nav:
  - Home: index.md
  - The aircraft and its validation: aircraft.md
  - The environments: environments.md
  - The vector env: vector-env.md
  - The trainer: training.md
  - Wind and uncertainty: wind.md
  - Robustness: robustness.md
  - Benchmarks: benchmarks.md
  - Learning results: results.md
  - Reproducing the paper: paper.md
  - The RL clients: clients.md
  - Decisions: decisions.md
  - Architecture: architecture.md
  - History: history.md
  - API reference: api.md
markdown_extensions:
  - tables
  - admonition
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: sphinx
            show_source: false
            show_root_heading: true
            heading_level: 3
            merge_init_into_class: true
            show_signature_annotations: true
validation:  # strict: every link and anchor of the pages resolves
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
