# `pip install pre-commit && pre-commit install`: ruff's lint (with its fixes) and formatter on every
# commit, configured in pyproject.toml ([tool.ruff]); the tests run the same checks (tests/test_lint.py)
repos:
  - repo: https://github.com/astral-sh/ruff-pre-commit
    rev: v0.17.7
    hooks:
      - id: ruff
        args: [--fix]
      - id: ruff-format
