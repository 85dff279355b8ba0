#!/usr/bin/env python3
"""Checks that calibrate's JSON reports in AFTER are those in BEFORE with the
`identifiability` object's fields moved to the top level (issue 11: the
report held the analysis twice). Usage: flattened.py BEFORE AFTER."""
import json, pathlib, sys

before, after = map(pathlib.Path, sys.argv[1:3])
bad = 0
for old_path in sorted(before.glob("*.json")):
    old = json.loads(old_path.read_text())
    new = json.loads((after / old_path.name).read_text())
    ident = old.pop("identifiability")
    for k, v in ident.items():
        if k in old and old[k] != v:
            print(f"{old_path.name}: top-level {k} differed from the analysis's")
            bad += 1
        old[k] = v
    if old != new:
        print(f"{old_path.name}: differs beyond the flattening")
        bad += 1
print(f"{len(list(before.glob('*.json')))} reports checked, {bad} problems")
sys.exit(1 if bad else 0)
