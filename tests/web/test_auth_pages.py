"""Pages need the read role once a token exists; the login form keeps the token in an
HttpOnly, SameSite=Strict cookie that counts for GET requests only, never in a URL."""

from __future__ import annotations

import re
from collections.abc import Iterator

import pytest
from fastapi.testclient import TestClient

from gate_service.api.app import create_app
from gate_service.db import tokens
from gate_service.db.engine import Database
from gate_service.settings import Settings
from gate_service.web.actions import form_check
from tests.web.data import claim, load_synthetic
from tests.web.test_verdict_api import _one_more_samebody_seed

HTML = {"accept": "text/html"}
NAME = "pairwise-law-distance"


@pytest.fixture
def guarded(database: Database) -> Iterator[tuple[TestClient, dict[str, str]]]:
    """A client on a database with one claim and a token of each role (by role)."""
    app = create_app(Settings(database_url=database.url), database)
    with TestClient(app, follow_redirects=False) as client:
        load_synthetic(client)
        assert client.post("/claims", json=claim(NAME)).status_code == 200
        with database.session() as session:
            made = {role: tokens.create(session, role, f"web-{role}") for role in tokens.ROLE_RANK}
        yield client, made


def _login(client: TestClient, token: str, next_path: str = "/") -> str:
    answer = client.post(
        "/login",
        content=f"token={token}&next={next_path}",
        headers={"content-type": "application/x-www-form-urlencoded"},
    )
    assert answer.status_code == 303, answer.text
    cookie: str = answer.headers["set-cookie"]
    location: str = answer.headers["location"]
    assert token not in location
    return cookie


def test_open_mode_needs_no_login(client: TestClient) -> None:
    assert client.get("/", headers=HTML).status_code == 200
    assert "service is open" in client.get("/login").text


def test_without_a_cookie_a_page_is_401_with_the_login_form(
    guarded: tuple[TestClient, dict[str, str]],
) -> None:
    client, _ = guarded
    for path in ("/", f"/claims/{NAME}", "/experiments/synthetic.pairwise.v1"):
        answer = client.get(path, headers=HTML)
        assert answer.status_code == 401, path
        assert answer.headers["content-type"].startswith("text/html")
        form = re.search(r'<form method="post" action="/login">.*?</form>', answer.text, re.S)
        assert form is not None and 'name="token" type="password"' in form.group(0)
        assert f'name="next" value="{path}"' in form.group(0)
    assert client.get(f"/claims/{NAME}/bootstrap.svg").status_code == 401


def test_the_login_form_sets_an_httponly_strict_cookie_that_opens_the_pages(
    guarded: tuple[TestClient, dict[str, str]],
) -> None:
    client, made = guarded
    wrong = client.post(
        "/login",
        content="token=gate_wrong&next=/",
        headers={"content-type": "application/x-www-form-urlencoded"},
    )
    assert wrong.status_code == 401 and "unknown or revoked token" in wrong.text
    assert "set-cookie" not in wrong.headers

    cookie = _login(client, made["read"], f"/claims/{NAME}")
    assert cookie.startswith(f"gate_token={made['read']};")
    attributes = {part.strip().lower() for part in cookie.split(";")[1:]}
    assert {"httponly", "samesite=strict", "path=/"} <= attributes
    assert "secure" not in attributes  # plain http on loopback: a Secure cookie would be dropped

    page = client.get(f"/claims/{NAME}", headers=HTML)  # the client keeps the cookie
    assert page.status_code == 200 and 'data-verdict="pass"' in page.text
    assert made["read"] not in page.text  # the token is in no link, form or URL of a page
    assert client.get("/", headers=HTML).status_code == 200
    assert client.get(f"/claims/{NAME}/bootstrap.svg").status_code == 200
    assert client.get("/verdicts").status_code == 200  # a GET of the API counts it too

    assert client.post("/logout").status_code == 303
    assert client.get("/", headers=HTML).status_code == 401


def test_the_cookie_counts_for_get_only(guarded: tuple[TestClient, dict[str, str]]) -> None:
    client, made = guarded
    _login(client, made["admin"])
    assert client.get("/verdicts").status_code == 200
    denied = client.post(f"/claims/{NAME}/evaluate")
    assert denied.status_code == 401  # an admin's cookie does not post
    bearer = {"authorization": f"Bearer {made['admin']}"}
    assert client.post(f"/claims/{NAME}/evaluate", headers=bearer).status_code == 200


def test_a_producer_token_is_not_enough_and_next_stays_local(
    guarded: tuple[TestClient, dict[str, str]],
) -> None:
    client, made = guarded
    _login(client, made["producer"])  # producer outranks read
    assert client.get("/", headers=HTML).status_code == 200
    for target in ("//evil.example/", "https://evil.example/", "/\\evil.example"):
        answer = client.post(
            "/login",
            content=f"token={made['read']}&next={target}",
            headers={"content-type": "application/x-www-form-urlencoded"},
        )
        assert answer.headers["location"] == "/", target


STALE = "same-body-beats-cross-body"
FORM = {"content-type": "application/x-www-form-urlencoded"}


def test_a_stale_verdict_shows_the_command_and_an_admin_a_button_that_runs_it(
    guarded: tuple[TestClient, dict[str, str]],
) -> None:
    client, made = guarded
    admin = {"authorization": f"Bearer {made['admin']}"}
    first = client.post("/claims", json=claim(STALE), headers=admin).json()
    _one_more_samebody_seed_as(client, admin)

    _login(client, made["read"])
    page = client.get(f"/claims/{STALE}", headers=HTML).text
    command = (
        'curl -X POST -H "Authorization: Bearer $GATE_TOKEN" '
        f"http://testserver/claims/{STALE}/evaluate"
    )
    assert f'<pre id="reevaluate-command">{command}</pre>' in page.replace("&#34;", '"')
    assert 'id="reevaluate"' not in page  # a read token sees the command, no button
    assert made["read"] not in page
    # a read cookie cannot use the form, even with a check made from its own token
    refused = client.post(
        f"/claims/{STALE}/reevaluate",
        content=f"check={form_check(made['read'], STALE)}",
        headers={**FORM, **HTML},
    )
    assert refused.status_code == 403 and "needs a signed-in admin token" in refused.text

    _login(client, made["admin"])
    page = client.get(f"/claims/{STALE}", headers=HTML).text
    check = form_check(made["admin"], STALE)
    form = re.search(r'<form method="post" action="([^"]+)" id="reevaluate">(.*?)</form>',
                     page, re.S)
    assert form is not None and form.group(1) == f"/claims/{STALE}/reevaluate"
    assert f'name="check" value="{check}"' in form.group(2)
    assert made["admin"] not in page  # the check is an HMAC of the token, not the token
    # the last hex digit changed ("0" would be no change when it already ends in 0)
    altered = check[:-1] + ("1" if check[-1] == "0" else "0")
    for wrong in ("", form_check(made["admin"], NAME), altered):
        answer = client.post(f"/claims/{STALE}/reevaluate", content=f"check={wrong}",
                             headers={**FORM, **HTML})
        assert answer.status_code == 403 and "check" in answer.text, wrong
    # another site's page: refused before the route (the cookie is SameSite=Strict too)
    crossed = client.post(f"/claims/{STALE}/reevaluate", content=f"check={check}",
                          headers={**FORM, "origin": "http://evil.example"})
    assert crossed.status_code == 403 and "cross-origin" in crossed.text
    assert client.get(f"/claims/{STALE}/verdicts").json()[0]["stale"] is True

    done = client.post(f"/claims/{STALE}/reevaluate", content=f"check={check}",
                       headers={**FORM, **HTML})
    assert done.status_code == 303 and done.headers["location"] == f"/claims/{STALE}"
    history = client.get(f"/claims/{STALE}/verdicts").json()
    assert [v["stale"] for v in history] == [False, True]
    assert history[0]["data_hash"] != first["data_hash"]
    assert history[1]["data_hash"] == first["data_hash"]
    page = client.get(f"/claims/{STALE}", headers=HTML).text
    assert 'id="stale"' not in page and 'id="reevaluate"' not in page


def _one_more_samebody_seed_as(client: TestClient, headers: dict[str, str]) -> None:
    client.headers.update(headers)
    try:
        _one_more_samebody_seed(client)
    finally:
        del client.headers["authorization"]
