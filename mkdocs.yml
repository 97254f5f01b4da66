# The documentation site: `make docs` builds it into site/, `make test` builds it with --strict
# (a broken link or a missing page fails). Nothing is fetched at build time: no remote fonts,
# no social or privacy plugins.
site_name: hsv_env
site_description: Hypersonic vehicle with centroid shift, a Gymnasium env with sliding-mode and PPO baselines
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  font: false
  features:
    - navigation.sections
    - content.code.copy
nav:
  - Home: index.md
  - Environment: env.md
  - Model: model.md
  - Benchmark: benchmark.md
  - Results: results.md
  - Controllers: controllers.md
  - Learned controllers: learned.md
  - Performance: performance.md
  - Performance history: performance-history.md
  - Faults and delay: faults.md
  - Attitude task: attitude.md
  - Campaigns: campaigns.md
  - Security: security.md
  - Zero-input experiment: zero-input.md
  - API reference: api.md
  - Changelog: changelog.md
exclude_docs: |
  hooks.py
hooks:
  - docs/hooks.py
extra_css:
  - stylesheets/extra.css
not_in_nav: |
  /campaigns/**
  /learned/**
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
markdown_extensions:
  - tables
  - admonition
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [python]
          options:
            # _core is compiled: its documented interface is the stub python/hsv_env/_core.pyi
            allow_inspection: false
            docstring_style: sphinx
            show_source: false
            show_root_heading: true
            members_order: source
            filters: ["!^_"]
