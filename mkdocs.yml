site_name: sim2d
site_description: A physics-based 2D simulator for teams of robots running decentralized coverage control
docs_dir: docs
site_dir: site
exclude_docs: |
  *.py
strict: true
validation:  # strict: a link the site cannot follow fails the build
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
theme:
  name: material
  features: [navigation.sections, content.code.copy]
hooks:
  - docs/hooks.py
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: ["."]
          options:
            docstring_style: null
            show_source: false
            show_root_heading: true
            members_order: source
            filters: ["!^_"]
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Examples: examples.md
  - World files: worlds.md
  - Controllers and tasks: algorithms.md
  - Architecture: architecture.md
  - Python API: api.md
  - Learning environments: learning.md
  - Live runs: live.md
  - The Robotarium and ROS: robotarium.md
  - The benchmark suite: suite.md
  - The report's claims:
      - Consensus: consensus.md
      - Coverage: coverage.md
      - Blanket coverage and formations: blanket.md
  - Reliability: reliability.md
  - Benchmarks: benchmarks.md
markdown_extensions:
  - tables
  - admonition
  - toc:
      permalink: true
