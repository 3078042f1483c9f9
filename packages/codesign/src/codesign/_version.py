"""The package's version, in a leaf module so that any module can import it without a loop
(``pyproject.toml`` holds the same string; a repository test checks that they agree)."""

__version__ = "0.1.0"
