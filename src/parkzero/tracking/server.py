"""A remote MLflow tracking server: is it there, and how long a request may take to find out.

MLflow's HTTP client retries a refused connection 7 times with exponential backoff (about four
minutes, `MLFLOW_HTTP_REQUEST_MAX_RETRIES`, `_BACKOFF_FACTOR`) and waits up to 120 s for an answer
(`MLFLOW_HTTP_REQUEST_TIMEOUT`). For a training that would mean a typo'd `tracking.uri` found out
after Ray has started and four minutes have gone, and a stalled driver each time the server blips.
So a run first asks the server's `/health` once, with a short timeout and no retry, and the
client's own retries are bounded to a few seconds (unless the user set those variables).
"""

from __future__ import annotations

import os
import urllib.error
import urllib.request
from urllib.parse import urlparse

from parkzero.errors import ParkzeroError

PROBE_TIMEOUT_S = 3.0
# MLflow's variables, set only where the user has not: two retries 1 s and 2 s apart, 30 s for a
# request (a checkpoint artifact is a few MB; a local server answers in milliseconds).
HTTP_DEFAULTS = {
    "MLFLOW_HTTP_REQUEST_MAX_RETRIES": "2",
    "MLFLOW_HTTP_REQUEST_BACKOFF_FACTOR": "1",
    "MLFLOW_HTTP_REQUEST_TIMEOUT": "30",
}


class TrackingError(ParkzeroError, RuntimeError):
    """The tracking server cannot be used (not reachable, or it refused the run)."""


def is_remote(uri: str) -> bool:
    """True for an MLflow server (http/https); file and database stores are local."""
    return urlparse(uri).scheme in ("http", "https")


def unreachable_reason(uri: str, timeout_s: float = PROBE_TIMEOUT_S) -> str | None:
    """None if an HTTP server answers at uri (any status: it is there); else why not."""
    url = uri.rstrip("/") + "/health"
    try:
        with urllib.request.urlopen(url, timeout=timeout_s):
            return None
    except urllib.error.HTTPError:
        return None  # it answered, if only to refuse /health
    except urllib.error.URLError as err:
        return str(err.reason)
    except OSError as err:  # timeouts, resets
        return f"{type(err).__name__}: {err}"


def require_reachable(uri: str) -> None:
    """TrackingError (one line, naming the URI) unless a remote uri's server answers now."""
    if not is_remote(uri):
        return
    reason = unreachable_reason(uri)
    if reason is not None:
        raise TrackingError(
            f"tracking.uri: no MLflow server answers at {uri} ({reason}); "
            "start it, or fix tracking.uri"
        )


def bound_http_retries() -> None:
    """Bounded retries and timeout for MLflow's HTTP client, where the user has not set them."""
    for key, value in HTTP_DEFAULTS.items():
        os.environ.setdefault(key, value)
