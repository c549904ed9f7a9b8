"""The JSON Schema of mission files, in draft 7 (what editors' YAML language
servers read)."""

from __future__ import annotations

import json

from trees.schema import Mission

DRAFT_7 = "http://json-schema.org/draft-07/schema#"


def mission_schema() -> dict:
    schema = Mission.model_json_schema(ref_template="#/definitions/{model}")
    schema["definitions"] = schema.pop("$defs", {})
    return {"$schema": DRAFT_7, "$id": "sliding-autonomy/mission.schema.json", **schema}


def mission_schema_text() -> str:
    return json.dumps(mission_schema(), indent=2, sort_keys=True)
