# Local hooks only: each calls the tool make lint calls, from the environment that has it
# (make venv, or any venv with the test extra), so nothing is fetched from the network.
#   pre-commit install        # then every commit runs them on the files it changes
#   pre-commit run --all-files
repos:
  - repo: local
    hooks:
      - id: ruff-check
        name: ruff check
        entry: ruff check --force-exclude
        language: system
        types_or: [python, pyi]
      - id: ruff-format
        name: ruff format --check
        entry: ruff format --check --force-exclude
        language: system
        types_or: [python, pyi]
      - id: mypy
        name: mypy (the package)
        entry: mypy
        language: system
        pass_filenames: false
        types_or: [python, pyi]
      - id: cargo-fmt
        name: cargo fmt --check
        entry: cargo fmt --all -- --check
        language: system
        pass_filenames: false
        types: [rust]
      - id: repository-words
        name: no development history in tracked text
        entry: python -m pytest -q tests/python/test_repository_words.py
        language: system
        pass_filenames: false
        always_run: true
