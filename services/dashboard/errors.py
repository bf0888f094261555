"""The dashboard's exception handlers: every error is ``{"detail": ..., "status": ...}``, never internals."""

from __future__ import annotations

import logging

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from starlette.exceptions import HTTPException as StarletteHTTPException

log = logging.getLogger("octofleet.dashboard")

BAD_JSON_TYPE = "json_invalid"


def error(status: int, detail: str, headers: dict | None = None, **extra: object) -> JSONResponse:
    """Return the uniform error body ``{"detail": ..., "status": ...}``."""
    return JSONResponse({"detail": detail, "status": status, **extra}, status_code=status, headers=headers)


def _loc(loc: tuple) -> str:
    """Return an error location like ``body.min.1``."""
    return ".".join(str(p) for p in loc)


async def on_validation_error(request: Request, exc: RequestValidationError) -> JSONResponse:
    """400 for a body that is not JSON, 422 (with every failing field) otherwise."""
    errors = exc.errors()
    bad_json = [e for e in errors if e.get("type") == BAD_JSON_TYPE]
    if bad_json:
        return error(400, f"request body is not valid JSON: {bad_json[0].get('ctx', {}).get('error', '')}")
    items = [{"loc": _loc(e["loc"]), "msg": e["msg"], "type": e["type"]} for e in errors]
    summary = "; ".join(f"{i['loc']}: {i['msg']}" for i in items)
    return error(422, f"invalid request: {summary}", errors=items)


async def on_http_error(request: Request, exc: StarletteHTTPException) -> JSONResponse:
    """Every HTTP error as ``{"detail": ...}`` with a clear message for unknown routes and methods."""
    detail = exc.detail
    if exc.status_code == 404 and detail == "Not Found":
        detail = f"no such route: {request.method} {request.url.path}"
    elif exc.status_code == 405 and detail == "Method Not Allowed":
        detail = f"method {request.method} is not allowed on {request.url.path}"
    return error(exc.status_code, str(detail), getattr(exc, "headers", None))


async def on_unexpected(request: Request, exc: Exception) -> JSONResponse:
    """Log a bug and answer 500 without internals."""
    log.exception("dashboard: %s %s failed", request.method, request.url.path)
    return error(500, "internal error (logged by the dashboard)")


def add_handlers(app: FastAPI) -> None:
    """Install the handlers on ``app``."""
    app.add_exception_handler(RequestValidationError, on_validation_error)
    app.add_exception_handler(StarletteHTTPException, on_http_error)
    app.add_exception_handler(Exception, on_unexpected)
