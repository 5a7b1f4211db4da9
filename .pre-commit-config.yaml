# The checks CI runs in `make lint` and `make typecheck`, on each commit. The hooks call the
# tools of the active environment (pinned in pyproject.toml's dev extra), so nothing is
# downloaded: activate the project's virtual environment, then `pre-commit install` once.
repos:
  - repo: local
    hooks:
      - id: ruff-format
        name: ruff format --check
        entry: python -m ruff format --check
        language: system
        types: [python]
        files: ^(auv_ray|tests|benchmarks|scripts|docker)/|^setup\.py$
      - id: ruff-check
        name: ruff check
        entry: python -m ruff check
        language: system
        types: [python]
        files: ^(auv_ray|tests|benchmarks|scripts|docker)/|^setup\.py$
      # The whole package, as CI checks it; a few seconds once .mypy_cache is warm.
      - id: mypy
        name: mypy auv_ray
        entry: python -m mypy auv_ray
        language: system
        types: [python]
        files: ^auv_ray/
        pass_filenames: false
