"""The HTTP client producers (and the CLI) use to talk to the gate.

Retries with exponential backoff on connection errors and 5xx/429; a 4xx answer is
final and raised as ``ServiceRefused`` carrying the service's detail. Posting a batch
again is safe: the service counts identical rows as duplicates.
"""

from __future__ import annotations

import json
import time
from collections.abc import Sequence
from typing import Any

import httpx

from schemas import Entity, ExperimentInfo, ExperimentSpec, IngestResponse, ResultRow
from schemas.experiments import ExperimentProtocol, ProtocolRecord

RETRY_STATUS = {429, 500, 502, 503, 504}


class ServiceError(RuntimeError):
    """The service could not be reached, or kept failing, after bounded retries."""


def key_text(key: Any) -> str:
    """A stored row's key in words: ``source ur5e, target panda, replicate 0``."""
    if isinstance(key, dict) and isinstance(key.get("unit"), dict):
        parts = [f"{name} {value}" for name, value in key["unit"].items()]
        if "replicate" in key:
            parts.append(f"replicate {key['replicate']}")
        return ", ".join(parts)
    return json.dumps(key, sort_keys=True, default=str)


def detail_text(detail: Any) -> str:
    """The service's ``detail`` as a sentence: a message as it is, the first located input
    error as ``field.path: what is wrong`` (and how many more), a key conflict as its
    message and the first keys; anything else as JSON."""
    if isinstance(detail, str):
        return detail
    if (
        isinstance(detail, list)
        and detail
        and all(isinstance(e, dict) and "loc" in e and "msg" in e for e in detail)
    ):
        first = detail[0]
        where = ".".join(str(p) for p in first["loc"] if p != "body")
        more = f" (and {len(detail) - 1} more)" if len(detail) > 1 else ""
        return f"{where + ': ' if where else ''}{first['msg']}{more}"
    if isinstance(detail, dict) and isinstance(detail.get("keys"), list) and "message" in detail:
        keys = detail["keys"]
        shown = "; ".join(key_text(k) for k in keys[:3])
        more = f" and {len(keys) - 3} more" if len(keys) > 3 else ""
        return f"{detail['message']}: {shown}{more}"
    return json.dumps(detail, sort_keys=True, default=str)


class ServiceRefused(RuntimeError):
    """The service answered with a 4xx: the request itself is wrong; retrying won't help."""

    def __init__(self, status: int, detail: Any, what: str) -> None:
        super().__init__(f"{what}: the service refused it ({status}): {detail_text(detail)}")
        self.status = status
        self.detail = detail


class ServiceNoAnswer(ServiceError):
    """The request was sent but no answer came (a read timeout, a dropped connection):
    the service may have done it. Never retried blindly (`GateClient.post_once`)."""


class GateClient:
    def __init__(
        self,
        url: str,
        token: str | None = None,
        *,
        timeout: float = 60.0,
        retries: int = 5,
        backoff: float = 0.5,
    ) -> None:
        headers = {"authorization": f"Bearer {token}"} if token else {}
        self.url = url.rstrip("/")
        self.retries = retries
        self.backoff = backoff
        self._http = httpx.Client(base_url=self.url, headers=headers, timeout=timeout)

    def close(self) -> None:
        self._http.close()

    def __enter__(self) -> GateClient:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()

    def request(self, method: str, path: str, what: str, **kwargs: Any) -> httpx.Response:
        last: str = ""
        for attempt in range(self.retries + 1):
            try:
                response = self._http.request(method, path, **kwargs)
            except httpx.TransportError as exc:
                last = f"cannot reach {self.url} ({type(exc).__name__}: {exc})"
            else:
                if response.status_code < 400:
                    return response
                if response.status_code not in RETRY_STATUS:
                    try:
                        detail = response.json().get("detail")
                    except ValueError:
                        detail = response.text
                    raise ServiceRefused(response.status_code, detail, what)
                last = f"{self.url} answered {response.status_code}"
            if attempt < self.retries:
                time.sleep(self.backoff * 2**attempt)
        raise ServiceError(f"{what}: {last} (gave up after {self.retries + 1} attempts)")

    def health(self) -> dict[str, Any]:
        result: dict[str, Any] = self.request("GET", "/healthz", "health check").json()
        return result

    def register_experiment(self, spec: ExperimentSpec) -> dict[str, Any]:
        body = spec.model_dump(mode="json", exclude_none=True)
        result: dict[str, Any] = self.request(
            "POST", "/experiments", f"registering experiment {spec.name}", json=body
        ).json()
        return result

    def experiment(self, name: str) -> ExperimentInfo | None:
        """The registered experiment ``name``, or None when it is not registered."""
        try:
            response = self.request("GET", f"/experiments/{name}", f"reading experiment {name}")
        except ServiceRefused as refused:
            if refused.status == 404:
                return None
            raise
        return ExperimentInfo.model_validate_json(response.content)

    def record_protocol(self, experiment: str, protocol: ExperimentProtocol) -> ProtocolRecord:
        response = self.request(
            "PUT",
            f"/experiments/{experiment}/protocol",
            f"recording the protocol of {experiment}",
            json=protocol.model_dump(mode="json"),
        )
        return ProtocolRecord.model_validate_json(response.content)

    def put_entity(self, entity: Entity, *, force: bool = False) -> dict[str, Any]:
        result: dict[str, Any] = self.request(
            "PUT",
            f"/entities/{entity.kind}/{entity.name}",
            f"registering entity {entity.kind}/{entity.name}",
            json={"attributes": entity.attributes},
            params={"force": "true"} if force else None,
        ).json()
        return result

    def post_results(self, experiment: str, rows: Sequence[ResultRow]) -> IngestResponse:
        payload = "".join(
            ['{"rows":[', ",".join(r.model_dump_json(exclude_none=True) for r in rows), "]}"]
        )
        response = self.request(
            "POST",
            f"/experiments/{experiment}/results",
            f"posting {len(rows)} rows to {experiment}",
            content=payload,
            headers={"content-type": "application/json"},
        )
        return IngestResponse.model_validate_json(response.content)

    def stored_keys(self, experiment: str) -> list[dict[str, Any]]:
        keys: list[dict[str, Any]] = self.request(
            "GET", f"/experiments/{experiment}/keys", f"reading stored keys of {experiment}"
        ).json()["keys"]
        return keys

    def units(self, experiment: str) -> dict[str, Any]:
        result: dict[str, Any] = self.request(
            "GET", f"/experiments/{experiment}/units", f"reading units of {experiment}"
        ).json()
        return result

    def post_once(self, path: str, what: str, body: Any, *, timeout: float) -> Any:
        """POST ``body`` and answer its JSON, retrying only where the service did nothing:
        a connection that never opened, or a 429/503 (busy, a store fault). A request
        that was sent and got no answer within ``timeout`` seconds raises
        `ServiceNoAnswer` instead of being posted again; any other 5xx is a
        `ServiceError`, a 4xx `ServiceRefused`."""
        last = ""
        for attempt in range(self.retries + 1):
            try:
                response = self._http.post(path, json=body, timeout=timeout)
            except (httpx.ConnectError, httpx.ConnectTimeout) as exc:
                last = f"cannot reach {self.url} ({type(exc).__name__}: {exc})"
            except httpx.TransportError as exc:
                raise ServiceNoAnswer(
                    f"{what}: sent, but {self.url} gave no answer within {timeout:g} s "
                    f"({type(exc).__name__})"
                ) from exc
            else:
                if response.status_code < 400:
                    return response.json()
                if response.status_code not in (429, 503):
                    try:
                        detail = response.json().get("detail")
                    except ValueError:
                        detail = response.text
                    if response.status_code >= 500:
                        raise ServiceError(
                            f"{what}: {self.url} answered {response.status_code}: {detail}"
                        )
                    raise ServiceRefused(response.status_code, detail, what)
                last = f"{self.url} answered {response.status_code}"
                retry_after = response.headers.get("retry-after", "")
                if attempt < self.retries and retry_after.isdigit():
                    time.sleep(min(float(retry_after), 60.0))
                    continue
            if attempt < self.retries:
                time.sleep(self.backoff * 2**attempt)
        raise ServiceError(f"{what}: {last} (gave up after {self.retries + 1} attempts)")

    def get(self, path: str, what: str, **kwargs: Any) -> Any:
        return self.request("GET", path, what, **kwargs).json()

    def post(self, path: str, what: str, body: Any) -> Any:
        return self.request("POST", path, what, json=body).json()
