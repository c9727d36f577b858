"""The package's version (one place; pyproject.toml's ``version`` must equal it, a test checks)."""

VERSION = "0.2.0"
