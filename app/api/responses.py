"""Responses the routers hand back already serialized."""

from __future__ import annotations

from fastapi import Response
from pydantic import BaseModel


def json_response(model: BaseModel, status_code: int = 200) -> Response:
    """``model`` as JSON, serialized once by pydantic's core.

    Returning a model lets FastAPI validate it again against ``response_model`` (in a
    further thread hop for a sync route); the hot reads skip that. The route keeps its
    ``response_model`` for the OpenAPI schema.
    """
    return Response(model.model_dump_json(), status_code=status_code, media_type="application/json")
