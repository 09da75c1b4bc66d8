"""The project's version, one place for the reports (pyproject.toml and blender_manifest.toml
carry the same string; tests/test_reports.py keeps the three equal)."""
VERSION = "0.1.0"
