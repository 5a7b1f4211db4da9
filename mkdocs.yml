# The documentation site: python -m mkdocs build --strict (make docs), offline (no web fonts, no
# CDN). Results tables in the pages are written by scripts/docs_tables.py from benchmarks/results/
# and the sweep files; tests/test_docs_tables.py fails when a committed page differs from it.
site_name: auv_ray
site_description: Reinforcement learning for autonomous surface vessels on Ray RLlib
docs_dir: docs
site_dir: site
strict: true

theme:
  name: material
  font: false          # no Google Fonts: the site builds and reads offline
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight

plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: ["."]
          options:
            docstring_style: google
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            members_order: source
            heading_level: 3
            show_signature_annotations: true
            separate_signature: true
            filters: ["!^_"]

markdown_extensions:
  - attr_list
  - admonition
  - tables
  - md_in_html
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true

# docs/results links to benchmarks/results: its Markdown reports are pages reached by links.
not_in_nav: |
  /results/**

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - The environment: environment.md
  - DreamerV2: dreamerv2.md
  - Sweeps: sweeps.md
  - Evaluation and insight tools: evaluation.md
  - Running on a cluster: cluster.md
  - Reliability: reliability.md
  - Experiments:
      - DreamerV2 ablation on PathFollowing: experiments/ablation.md
      - Path following, three seeds: experiments/path-following.md
      - DreamerV2 against PPO on MovingObstacles: experiments/dreamer-vs-ppo.md
      - Corner cutting and the look-ahead point: experiments/corner-cutting.md
      - The seeds main job: experiments/seeds-quick.md
      - bfloat16 against float32: experiments/bfloat16.md
      - Update speed: update_speed.md
      - Early learning checks: experiments/learning-checks.md
  - API reference:
      - Environment: api/envs.md
      - DreamerV2: api/dreamerv2.md
      - Experiments and sweeps: api/experiments.md
      - Evaluation: api/evaluation.md
  - Changelog: changelog.md
  - References: references.md
