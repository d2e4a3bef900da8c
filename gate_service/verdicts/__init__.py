"""The claim → verdict → dashboard arrow, in one package.

- `service`: submit a claim, evaluate it (in the `pool`, under its time limit), and read
  the snapshot of data a claim is evaluated on;
- `board`: a claim's verdict history and the dashboard of current verdicts (the stale
  and family overlays);
- `families`: the family-wise adjustment (Holm, BH) of the verdicts of a family;
- `pool`: the bounded worker processes that run evaluations with a time limit.

It sits between the HTTP layers (`api`, `web`) and the domain below it (`claims`, `db`):
routes and pages reach claims and statistics only through here.
"""
