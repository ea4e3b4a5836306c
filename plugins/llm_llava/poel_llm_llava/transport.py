"""JSON over HTTP with the standard library, turning every transport failure into a clear PoelError.

Servers are local processes the user started; when one is down, slow or
unhappy the message says which server, what happened and what to try,
instead of a urllib traceback.
"""

from __future__ import annotations

import http.client
import json
import urllib.error
import urllib.request
from typing import Any

from poel_core.errors import PoelError


class ServerError(PoelError):
    """A server answered with an HTTP error; ``status`` and ``detail`` let callers react to it."""

    def __init__(self, message: str, hint: str, status: int, detail: str) -> None:
        super().__init__(message, hint)
        self.status = status
        self.detail = detail


def request_json(
    url: str,
    payload: dict[str, Any] | None = None,
    *,
    what: str,
    timeout: float,
    headers: dict[str, str] | None = None,
    hint: str = "",
) -> dict[str, Any]:
    """POST ``payload`` (or GET when None) and return the decoded JSON object."""
    data = None if payload is None else json.dumps(payload).encode("utf-8")
    req = urllib.request.Request(url, data=data, method="GET" if data is None else "POST")
    req.add_header("Accept", "application/json")
    if data is not None:
        req.add_header("Content-Type", "application/json")
    for key, value in (headers or {}).items():
        req.add_header(key, value)
    try:
        with urllib.request.urlopen(req, timeout=timeout) as resp:
            body = resp.read()
    except urllib.error.HTTPError as exc:
        detail = _error_detail(exc.read())
        raise ServerError(
            f"{what} at {url} answered HTTP {exc.code}: {detail}", hint or "check the server's log", exc.code, detail
        ) from None
    except TimeoutError:
        raise _timeout(what, url, timeout) from None
    except urllib.error.URLError as exc:
        if isinstance(exc.reason, TimeoutError):
            raise _timeout(what, url, timeout) from None
        raise PoelError(f"cannot reach {what} at {url}: {exc.reason}",
                        hint or "start the server, or check the --set interpreter.server=URL") from None
    except (ConnectionError, http.client.HTTPException) as exc:
        raise PoelError(f"{what} at {url} dropped the connection: {exc}",
                        hint or "check that the server is running and healthy") from None
    try:
        decoded = json.loads(body)
    except (json.JSONDecodeError, UnicodeDecodeError):
        raise PoelError(f"{what} at {url} did not answer with JSON: {body[:200]!r}",
                        "check that --set interpreter.server points at the model server "
                        "and interpreter.api matches it") from None
    if not isinstance(decoded, dict):
        raise PoelError(f"{what} at {url} answered a JSON {type(decoded).__name__}, not an object",
                        "check that --set interpreter.api matches the server")
    return decoded


def _timeout(what: str, url: str, timeout: float) -> PoelError:
    return PoelError(f"{what} at {url} did not answer within {timeout:g} s",
                     "raise the limit with --set interpreter.timeout=SECONDS, or check that the server is not stuck")


def _error_detail(body: bytes) -> str:
    """Ollama says {"error": "..."}, OpenAI servers {"error": {"message": "..."}}; else the start of the body."""
    text = body.decode("utf-8", "replace")
    try:
        data = json.loads(text)
    except json.JSONDecodeError:
        return text.strip()[:300] or "(empty body)"
    error = data.get("error", data.get("detail", data)) if isinstance(data, dict) else data
    if isinstance(error, dict):
        error = error.get("message", error)
    return " ".join(str(error).split())[:300]
