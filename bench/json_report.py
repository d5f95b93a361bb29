"""Writes a bench script's JSON report atomically (a temporary file, then a rename), so an
interrupted run never leaves a half-written report."""
import json, os


def write_json(path, report):
    with open(path + '.tmp', 'w') as f:
        json.dump(report, f, indent=1)
    os.replace(path + '.tmp', path)
