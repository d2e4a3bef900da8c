"""``gate check``: one line per claim (and the explanation of a fail or an inconclusive),
exit codes 0 / 1 / 2, JUnit XML, the Markdown summary and the step summary."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path
from xml.etree import ElementTree as ET

import pytest
import yaml

from gate_service.cli.check import line
from gate_service.cli.check_report import MARKER
from producers.client import GateClient
from producers.runner import run_producer
from tests.cli.test_check_report import parse_table
from tests.utils.paths import REPO
from tests.utils.server import LiveServer


@pytest.fixture
def db_url(sqlite_url: str) -> str:
    return sqlite_url


@pytest.fixture
def server(live_server: LiveServer, tmp_path: Path) -> LiveServer:
    plan = tmp_path / "plan.json"
    plan.write_text(json.dumps({"pairwise": None, "diversity": None, "samebody": {"seeds": 10}}))
    with GateClient(live_server.url) as client:
        run_producer("synthetic", str(plan), client, workers=0, progress=False)
    return live_server


CLAIM = {
    "name": "same-body", "kind": "contrast", "experiment": "synthetic.samebody.v1",
    "measures": ["gain_same", "gain_cross"], "direction": "greater", "n_boot": 1000,
}


def check(
    url: str, path: Path, *extra: str, summary: Path | None = None
) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k != "GITHUB_STEP_SUMMARY"}
    if summary is not None:
        env["GITHUB_STEP_SUMMARY"] = str(summary)
    return subprocess.run(
        [sys.executable, "-m", "gate_service.cli", "check", str(path), "--url", url, *extra],
        capture_output=True, text=True, cwd=REPO, env=env, timeout=300,
    )


def write(path: Path, claims: list[dict[str, object]]) -> Path:
    path.write_text(yaml.safe_dump({"defaults": {"seed": 0}, "claims": claims}))
    return path


def test_expected_verdicts_exit_0_and_write_junit(server: LiveServer, tmp_path: Path) -> None:
    variance = {"name": "no-variance-claim", "kind": "contrast", "experiment": "synthetic.samebody.v1",
                "measures": ["gain_cross", "gain_same"], "direction": "greater", "expect": "fail",
                "n_boot": 1000}
    path = write(tmp_path / "claims.yaml", [{**CLAIM, "expect": "pass"}, variance])
    report = tmp_path / "report.xml"
    done = check(server.url, path, "--junit", str(report))
    assert done.returncode == 0, done.stdout + done.stderr
    lines = done.stdout.strip().splitlines()
    assert len(lines) == 3 and lines[0].startswith("ok") and "same-body" in lines[0]
    assert lines[1].startswith("ok") and lines[2].startswith("     mean paired difference -0.063")
    assert "CI [" in lines[0] and "2 of 2 verdicts as expected" in done.stderr
    assert re.search(r"CI \[[^]]+\] +mde +\d\.\d{3} vs ", lines[0]), lines[0]
    suite = ET.parse(report).getroot()
    assert suite.get("tests") == "2" and suite.get("failures") == "0"
    assert [c.get("name") for c in suite.iter("testcase")] == ["same-body", "no-variance-claim"]


def test_the_line_shows_the_mde() -> None:
    verdict = {
        "claim": "c", "verdict": "pass", "estimate": 0.067, "ci": [0.041, 0.093],
        "strongest_baseline": None, "power": {"mde": 0.031}, "expect": "pass",
    }
    assert line(verdict, True) == (
        f"ok   {'c':<36} {'pass':<12} est  +0.067 CI {'[+0.041, +0.093]':<18} mde 0.031 "
        f"vs {'—':<13} expect pass"
    )
    undetectable = {**verdict, "power": {"mde": None}, "ci": None}
    assert " CI —                  mde     — vs " in line(undetectable, None)


def test_a_verdict_other_than_expected_exits_1(server: LiveServer, tmp_path: Path) -> None:
    path = write(tmp_path / "claims.yaml", [{**CLAIM, "expect": "fail"}])
    report = tmp_path / "report.xml"
    done = check(server.url, path, "--junit", str(report))
    assert done.returncode == 1
    assert done.stdout.startswith("FAIL") and "expect fail" in done.stdout
    failure = ET.parse(report).getroot().find("testcase/failure")
    assert failure is not None and "expected fail" in (failure.get("message") or "")


def test_no_expect_means_pass(server: LiveServer, tmp_path: Path) -> None:
    assert check(server.url, write(tmp_path / "c.yaml", [CLAIM])).returncode == 0


def test_invalid_file_connection_or_claim_exit_2(server: LiveServer, tmp_path: Path) -> None:
    broken = tmp_path / "broken.yaml"
    broken.write_text("claims: [unclosed")
    done = check(server.url, broken)
    assert done.returncode == 2 and "cannot read the claim file" in done.stderr
    bad = write(tmp_path / "bad.yaml", [{**CLAIM, "direction": "sideways"}])
    done = check(server.url, bad)
    assert done.returncode == 2 and "claim same-body: contrast.direction" in done.stderr
    refused = write(tmp_path / "refused.yaml", [{**CLAIM, "measures": ["gain_same", "nope"]}])
    done = check(server.url, refused)
    assert done.returncode == 2 and "422" in done.stderr
    done = check("http://127.0.0.1:9", write(tmp_path / "ok.yaml", [CLAIM]), "--retries", "0")
    assert done.returncode == 2 and "cannot reach" in done.stderr
    assert check(server.url, tmp_path / "missing.yaml").returncode == 2


@pytest.mark.parametrize(
    ("option", "line_"),
    [
        ("--junit", "gate: error: --junit /proc/nope/x.xml: no such directory /proc/nope"),
        ("--markdown", "gate: error: --markdown /proc/nope/x.xml: no such directory /proc/nope"),
        ("summary", "gate: error: $GITHUB_STEP_SUMMARY /proc/nope/x.xml: no such directory "
                    "/proc/nope"),
    ],
)
def test_an_unwritable_output_path_is_one_error_line_before_any_claim_is_posted(
    server: LiveServer, tmp_path: Path, option: str, line_: str
) -> None:
    path = write(tmp_path / "claims.yaml", [{**CLAIM, "expect": "pass"}])
    bad = Path("/proc/nope/x.xml")
    if option == "summary":
        done = check(server.url, path, summary=bad)
    else:
        done = check(server.url, path, option, str(bad))
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert done.stderr.splitlines() == [line_]
    assert done.stdout == ""  # checked up front: nothing was posted
    with server.client() as client:
        assert client.get("/claims").json() == []


def test_an_output_path_that_is_a_directory_is_refused(server: LiveServer, tmp_path: Path) -> None:
    path = write(tmp_path / "claims.yaml", [CLAIM])
    done = check(server.url, path, "--markdown", str(tmp_path))
    assert done.returncode == 2
    assert done.stderr.splitlines() == [f"gate: error: --markdown {tmp_path}: is a directory"]


# Each claim's verdict on the fixture's ten same-body seeds (checked in-process as well):
UNDERPOWERED = {  # n = 4: the smallest sign-flip p is 2/16 >= 0.05, so no effect is detectable
    **CLAIM, "name": "four-seeds", "where": {"seed": [0, 1, 2, 3]}, "expect": "pass",
}
REFUTED = {  # the reverse difference: -0.063, far beyond its mde 0.032: a refutation
    **CLAIM, "name": "reversed", "measures": ["gain_cross", "gain_same"], "expect": "fail",
}
NOTHING = {**CLAIM, "name": "no-seeds", "where": {"seed": ["99"]}, "expect": "inconclusive"}


def _block(stdout: str, name: str) -> list[str]:
    """The claim's line and the indented lines under it."""
    lines = stdout.splitlines()
    start = next(i for i, text in enumerate(lines) if f" {name} " in text)
    block = [lines[start]]
    for text in lines[start + 1:]:
        if not text.startswith("     "):
            break
        block.append(text)
    return block


def test_fail_and_inconclusive_explain_themselves(server: LiveServer, tmp_path: Path) -> None:
    claims = [{**CLAIM, "expect": "pass"}, UNDERPOWERED, REFUTED, NOTHING]
    path = write(tmp_path / "claims.yaml", claims)
    report, table = tmp_path / "report.xml", tmp_path / "check.md"
    done = check(server.url, path, "--junit", str(report), "--markdown", str(table))
    assert done.returncode == 1, done.stdout + done.stderr  # four-seeds fails, expected pass
    assert "3 of 4 verdicts as expected" in done.stderr

    assert len(_block(done.stdout, "same-body")) == 1  # a pass needs no explanation
    underpowered = _block(done.stdout, "four-seeds")
    assert underpowered[0].startswith("FAIL") and " fail " in underpowered[0]  # the word stays
    explained = " ".join(text.strip() for text in underpowered[1:])
    assert explained.startswith(
        "not shown (underpowered: no effect of any size is detectable at 4 pairs); "
        "mean paired difference +0.077"
    ), explained
    refuted = " ".join(text.strip() for text in _block(done.stdout, "reversed")[1:])
    assert "lies below 0, not above as claimed" in refuted and "underpowered" not in refuted
    nothing = " ".join(text.strip() for text in _block(done.stdout, "no-seeds")[1:])
    assert nothing.startswith('no units match where {"seed": ["99"]}'), nothing

    failures = {
        c.get("name"): c.find("failure") for c in ET.parse(report).getroot().iter("testcase")
    }
    assert [name for name, f in failures.items() if f is not None] == ["four-seeds"]
    message = failures["four-seeds"].get("message")  # type: ignore[union-attr]
    assert message is not None and message.startswith(
        "verdict fail, expected pass: not shown (underpowered: no effect of any size is "
        "detectable at 4 pairs); mean paired difference +0.077"
    ), message

    text = table.read_text()
    assert text.startswith(MARKER + "\n")
    assert "gate check failed: 3 of 4 verdicts as expected (1 pass, 2 fail, 1 inconclusive, " \
        "0 descriptive)" in text
    header, rows = parse_table(text)
    assert header == ["", "claim", "expect", "verdict", "estimate", "CI", "strongest baseline",
                      "MDE", "reason"]
    by_name = {row[1]: dict(zip(header, row, strict=True)) for row in rows}
    assert list(by_name) == ["same-body", "four-seeds", "reversed", "no-seeds"]
    assert by_name["four-seeds"][""] == "❌" and by_name["four-seeds"]["verdict"] == "fail"
    assert by_name["four-seeds"]["MDE"] == "—"
    assert by_name["four-seeds"]["reason"].startswith("not shown (underpowered: no effect")
    assert by_name["reversed"][""] == "✅" and by_name["reversed"]["estimate"] == "-0.063"
    assert by_name["no-seeds"]["verdict"] == "inconclusive"


def test_the_markdown_is_appended_to_the_step_summary(server: LiveServer, tmp_path: Path) -> None:
    path = write(tmp_path / "claims.yaml", [CLAIM])
    summary = tmp_path / "summary.md"
    summary.write_text("earlier step\n")
    done = check(server.url, path, summary=summary)
    assert done.returncode == 0, done.stderr
    first = summary.read_text()
    assert first.startswith("earlier step\n" + MARKER + "\n")
    assert "gate check passed: 1 of 1 verdicts as expected" in first
    # --markdown naming the step summary itself: appended once, not written twice
    done = check(server.url, path, "--markdown", str(summary), summary=summary)
    assert done.returncode == 0, done.stderr
    second = summary.read_text()
    assert second.startswith(first) and second.count(MARKER) == 2


def test_the_url_comes_from_gate_url(server: LiveServer, tmp_path: Path) -> None:
    path = write(tmp_path / "claims.yaml", [CLAIM])
    done = subprocess.run(
        [sys.executable, "-m", "gate_service.cli", "check", str(path)],
        capture_output=True, text=True, cwd=REPO, env={**os.environ, "GATE_URL": server.url},
        timeout=300,
    )
    assert done.returncode == 0, done.stdout + done.stderr
    assert "1 of 1 verdicts as expected" in done.stderr


@pytest.mark.slow
def test_the_example_workflow_claim_file_holds_on_the_planted_plan(live_server: LiveServer) -> None:
    """What .github/workflows/gate.yml runs: the planted plan, then claims/synthetic.yaml."""
    with GateClient(live_server.url) as client:
        run_producer("synthetic", "planted", client, workers=2, progress=False)
    done = check(live_server.url, REPO / "claims" / "synthetic.yaml")
    assert done.returncode == 0, done.stdout + done.stderr


# -- the claim file is untrusted: every failure of reading it is exit 2, one line -----------

CONTRAST = ("  kind: contrast\n  experiment: synthetic.samebody.v1\n"
            "  measures: [gain_same, gain_cross]\n  direction: greater\n")


def _laughs(levels: int = 9) -> str:
    """A billion-laughs `where`: 10 ** levels copies of 'x' once expanded."""
    anchors = ["    k0: &a0 [x, x, x, x, x, x, x, x, x, x]"]
    anchors += [f"    k{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 10) + "]" for i in range(1, levels)]
    return "claims:\n- name: laughs\n" + CONTRAST + "  where:\n" + "\n".join(anchors) + "\n"


@pytest.mark.parametrize(
    ("content", "message"),
    [
        pytest.param("claims:\n- name: caf\xe9\n".encode("latin-1"),
                     "f.yaml: the claim file is not UTF-8 text (byte 0xe9 at offset 19); "
                     "save it as UTF-8", id="latin-1"),
        pytest.param(("claims: " + "[" * 20_000 + "]" * 20_000 + "\n").encode(),
                     "f.yaml: cannot read the claim file: line 1, column 40: nested deeper "
                     "than 32 levels", id="nested-20000"),
        pytest.param(("claims:\n- name: deep\n" + CONTRAST + "  where: {seed: " + "[" * 5_000
                      + "1" + "]" * 5_000 + "}\n").encode(),
                     "f.yaml: cannot read the claim file: line 7, column 45: nested deeper "
                     "than 32 levels", id="deep-where"),
        pytest.param(_laughs().encode(),
                     "f.yaml: cannot read the claim file: line 12, column 49: over 100000 values "
                     "once its YAML aliases are expanded (one alias counts everything it names)",
                     id="billion-laughs"),
        pytest.param(("claims:\n- name: cycle\n" + CONTRAST + "  where: {seed: &s [1, *s]}\n")
                     .encode(),
                     "f.yaml: cannot read the claim file: line 7, column 24: the alias *s refers "
                     "to a node that contains it", id="cyclic-alias"),
        pytest.param(("claims:\n- name: tall\n" + CONTRAST + "  hypothesis: &h " + "[" * 20
                      + "]" * 20 + "\n  where: {seed: " + "[" * 12 + "*h" + "]" * 12 + "}\n")
                     .encode(),
                     "f.yaml: cannot read the claim file: line 8, column 29: nested deeper than "
                     "32 levels (YAML aliases expanded)", id="alias-deeper-than-the-bound"),
        pytest.param(("claims:\n- name: nested\n" + CONTRAST + "  where: {seed: [[1]]}\n").encode(),
                     "f.yaml: claim nested: where: seed: a list is not a scalar (a string, "
                     "number, bool or null)", id="where-nested-list"),
        pytest.param(("claims:\n- name: wide\n" + CONTRAST + "  where: {seed: ["
                      + ",".join(map(str, range(1_001))) + "]}\n").encode(),
                     "f.yaml: claim wide: where: seed: 1001 values (at most 1000)", id="where-wide"),
        pytest.param(("claims:\n- name: long\n" + CONTRAST + "  where: {heldout: " + "x" * 257
                      + "}\n").encode(),
                     "f.yaml: claim long: where: heldout: a string of 257 characters (at most "
                     "256)", id="where-long-string"),
    ],
)
def test_a_hostile_claim_file_is_exit_2_with_one_line(
    tmp_path: Path, content: bytes, message: str
) -> None:
    path = tmp_path / "f.yaml"
    path.write_bytes(content)
    # no service is needed: the file is refused before any connection; the memory cap
    # turns an unbounded expansion into a failure of this test, not of the machine
    done = subprocess.run(
        ["bash", "-c", 'ulimit -v 4000000; exec "$@"', "-", sys.executable, "-m",
         "gate_service.cli", "check", "f.yaml", "--url", "http://127.0.0.1:9", "--retries", "0"],
        capture_output=True, text=True, cwd=tmp_path, env={**os.environ, "PYTHONPATH": str(REPO)},
        timeout=120,
    )
    assert done.returncode == 2, done.stderr[-2000:]
    assert done.stderr.splitlines() == [f"gate: error: {message}"]


def test_a_byte_order_mark_and_aliases_within_the_bounds_are_accepted(tmp_path: Path) -> None:
    from gate_service.cli.check import load_claims

    path = tmp_path / "bom.yaml"
    path.write_bytes(b"\xef\xbb\xbf" + yaml.safe_dump({"claims": [CLAIM]}).encode())
    assert load_claims(path) == [CLAIM]
    # yaml.safe_dump writes an anchor and an alias for a list two claims share
    shared = ["gain_same", "gain_cross"]
    text = yaml.safe_dump({"claims": [{**CLAIM, "measures": shared},
                                      {**CLAIM, "name": "again", "measures": shared}]})
    assert "*id001" in text
    path.write_text(text)
    assert [c["measures"] for c in load_claims(path)] == [shared, shared]


def test_a_bug_in_gate_check_is_exit_2_never_1(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """Exit 1 means 'a verdict differs'; the gate's own failure must not read as one."""
    from gate_service.cli import check as check_module
    from gate_service.cli import main

    def broken(path: Path) -> list[dict[str, object]]:
        raise KeyError("verdict")

    monkeypatch.setattr(check_module, "load_claims", broken)
    assert main(["check", str(tmp_path / "c.yaml"), "--url", "http://127.0.0.1:9"]) == 2
    err = capsys.readouterr().err
    assert "Traceback" in err  # the bug is shown ...
    assert err.splitlines()[-1] == (  # ... and ends in the one line CI reads
        "gate: error: internal error in gate check (KeyError: 'verdict'); this is a bug in "
        "the gate, not a verdict: please report it with the traceback above"
    )


@pytest.mark.parametrize(
    ("where", "ok"),
    [
        ({"seed": [0, 1, 2]}, True), ({"heldout": "ur5e"}, True), ({"k": None}, True),
        ({"seed": [[0]]}, False), ({"seed": {"a": 1}}, False), ({"seed": list(range(1_001))}, False),
        ({"heldout": "x" * 257}, False), ({f"k{i}": 1 for i in range(65)}, False),
        ({"seed": float("inf")}, False),
    ],
)
def test_the_service_bounds_where_as_gate_check_does(where: dict[str, object], ok: bool) -> None:
    """The wire model holds the same bounds, so a claim posted directly is held to them."""
    from pydantic import TypeAdapter, ValidationError

    from schemas import ClaimSpec

    adapter: TypeAdapter[object] = TypeAdapter(ClaimSpec)
    if ok:
        assert adapter.validate_python({**CLAIM, "where": where}).where == where  # type: ignore[attr-defined]
    else:
        with pytest.raises(ValidationError, match="where"):
            adapter.validate_python({**CLAIM, "where": where})


#: A diversity contrast without volume control: the service refuses it at registration (422).
UNCONTROLLED = {
    "name": "diversity-without-volume-control", "kind": "contrast",
    "experiment": "synthetic.diversity.v1", "outcome": "success_fewshot", "factor": "k",
    "levels": [6, 1], "paired_by": ["heldout"], "direction": "greater", "n_boot": 1000,
}


def test_an_expected_refusal_counts_and_prints_its_reason(
    server: LiveServer, tmp_path: Path
) -> None:
    path = write(tmp_path / "claims.yaml",
                 [{**CLAIM, "expect": "pass"}, {**UNCONTROLLED, "expect": "refused"}])
    report, table = tmp_path / "report.xml", tmp_path / "check.md"
    done = check(server.url, path, "--junit", str(report), "--markdown", str(table))
    assert done.returncode == 0, done.stdout + done.stderr
    assert "2 of 2 verdicts as expected" in done.stderr
    block = _block(done.stdout, "diversity-without-volume-control")
    assert block[0].startswith("ok   diversity-without-volume-control")
    assert " refused " in block[0] and block[0].endswith("expect refused")
    reason = " ".join(text.strip() for text in block[1:])
    assert reason.startswith("refused: volume_control: a contrast over the diversity factor "
                             "'k' is volume-confounded"), reason
    cases = {c.get("name"): c for c in ET.parse(report).getroot().iter("testcase")}
    assert cases["diversity-without-volume-control"].find("failure") is None
    out = cases["diversity-without-volume-control"].findtext("system-out") or ""
    assert out.startswith("refused (422): volume_control:")
    text = table.read_text()
    assert "gate check passed: 2 of 2 verdicts as expected (1 pass, 0 fail, 0 inconclusive, " \
        "0 descriptive, 1 refused)" in text
    header, rows = parse_table(text)
    by_name = {row[1]: dict(zip(header, row, strict=True)) for row in rows}
    refused = by_name["diversity-without-volume-control"]
    assert refused[""] == "✅" and refused["verdict"] == "refused"
    assert refused["reason"].startswith("refused by the service (422): volume_control:")


def test_expect_refused_with_a_verdict_is_a_mismatch(server: LiveServer, tmp_path: Path) -> None:
    path = write(tmp_path / "claims.yaml", [{**CLAIM, "expect": "refused"}])
    report = tmp_path / "report.xml"
    done = check(server.url, path, "--junit", str(report))
    assert done.returncode == 1, done.stdout + done.stderr
    assert done.stdout.startswith("FAIL same-body") and "expect refused" in done.stdout
    assert "expected the service to refuse this claim (422); it gave a verdict" in done.stdout
    assert "0 of 1 verdicts as expected" in done.stderr
    failure = ET.parse(report).getroot().find("testcase/failure")
    assert failure is not None and "expected refused" in (failure.get("message") or "")


@pytest.mark.parametrize("expect", [None, "fail"])
def test_a_refusal_not_expected_is_still_exit_2(
    server: LiveServer, tmp_path: Path, expect: str | None
) -> None:
    claim = {**UNCONTROLLED, **({"expect": expect} if expect else {})}
    done = check(server.url, write(tmp_path / "claims.yaml", [claim]))
    assert done.returncode == 2, done.stdout + done.stderr
    assert "422" in done.stderr and "volume-confounded" in done.stderr


def test_interim_is_exit_3_unless_expected(server: LiveServer, tmp_path: Path) -> None:
    """A claim whose plan is not reached is interim: 'wait', exit 3 (not 0, not 1); a file
    that expects interim exits 0; a mismatch elsewhere still exits 1."""
    planned = {**CLAIM, "name": "same-body-planned", "plan": {"units": 1000}}
    result = check(server.url, write(tmp_path / "c.yaml", [planned]))
    assert result.returncode == 3, result.stdout + result.stderr
    first = result.stdout.splitlines()[0]
    assert first.startswith("wait same-body-planned") and " interim " in first
    assert "before the plan is reached" in result.stdout
    assert "1 interim, not decided yet (exit 3)" in result.stderr
    expects = check(server.url, write(tmp_path / "d.yaml", [{**planned, "expect": "interim"}]))
    assert expects.returncode == 0, expects.stdout + expects.stderr
    wrong = {**CLAIM, "name": "same-body-wrong", "expect": "fail", "sequential": {"looks": 1}}
    both = check(server.url, write(tmp_path / "e.yaml", [planned, wrong]))
    assert both.returncode == 1, both.stdout + both.stderr
