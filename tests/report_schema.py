"""docs/report.schema.json applied to reports: every report.json and summary.json a test leaves
in its tmp_path is validated (tests/blender/conftest.py), strictly parsed (no NaN/Infinity)."""
import json
from pathlib import Path

import jsonschema

SCHEMA_PATH = Path(__file__).resolve().parents[1] / "docs" / "report.schema.json"
_validator = None


def validator():
    global _validator
    if _validator is None:
        schema = json.loads(SCHEMA_PATH.read_text())
        jsonschema.Draft202012Validator.check_schema(schema)
        _validator = jsonschema.Draft202012Validator(schema)
    return _validator


def strict_load(path):
    def refuse(c):
        raise ValueError(f"{c} in {path}")
    return json.loads(Path(path).read_text(), parse_constant=refuse)


def validate_tree(root) -> int:
    """Validates every report.json and summary.json under root; returns how many."""
    n = 0
    for path in sorted(Path(root).rglob("*.json")):
        if path.name in ("report.json", "summary.json"):
            data = strict_load(path)
            if data.get("kind") == "library":  # a library check's summary (docs/libraries.md), strict JSON too
                continue
            validator().validate(data)
            n += 1
    return n
