"""Export a service's embodiment results as the files committed under data/.

    python scripts/export_results.py --url http://127.0.0.1:8000 --out data
    python scripts/export_results.py --url ... --out data --experiment embodiment.campaign.v1

Writes ``<experiment>.csv`` (``GET /experiments/{name}/results?format=csv``, every
row with its provenance) for each embodiment experiment the service holds, and
``entities.morphology.json`` (the 29 bodies as Entity objects), which is what
``gate demo --data`` and ``gate import`` read back. With ``--experiment`` (repeatable)
only those experiments' CSVs are written, and the entities only with ``--entities``: a
run of one plan then leaves the other committed files alone.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import httpx

from gate_service.cli.demo import EXPERIMENTS  # the files gate demo --data loads back


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--url", required=True)
    parser.add_argument("--out", default="data")
    parser.add_argument(
        "--experiment",
        action="append",
        choices=EXPERIMENTS,
        help="export only this experiment (repeatable; default: every one the service holds)",
    )
    parser.add_argument(
        "--entities",
        action="store_true",
        help="with --experiment, also write entities.morphology.json (always written without)",
    )
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    with httpx.Client(base_url=args.url, timeout=300) as client:
        for name in args.experiment or EXPERIMENTS:
            answer = client.get(f"/experiments/{name}/results", params={"format": "csv"})
            if answer.status_code == 404:
                continue
            answer.raise_for_status()
            (out / f"{name}.csv").write_text(answer.text)
            print(f"{out / f'{name}.csv'}: {answer.text.count(chr(10)) - 1} rows")
        if args.experiment and not args.entities:
            return
        entities = [
            {"kind": e["kind"], "name": e["name"], "attributes": e["attributes"]}
            for e in client.get("/entities/morphology").raise_for_status().json()
        ]
        (out / "entities.morphology.json").write_text(json.dumps(entities, indent=1) + "\n")
        print(f"{out / 'entities.morphology.json'}: {len(entities)} entities")


if __name__ == "__main__":
    main()
