#!/usr/bin/env python3
"""Regenerates the measured tables of the README and docs (`./run figures`).

Every table a script in bench/ prints is marked in the Markdown files where it appears:

    <!-- figures: scenarios_table -->
    ...the script's output, provenance line (machine, cores, load, date) included...
    <!-- /figures -->

This runs each named script (default: every one that some file marks), and replaces the text
between its markers in every README.md and docs/*.md that holds them. A script that fails leaves
every file as it was. tests/e2e/documented_figures_test.cpp checks the deterministic columns of the
scenarios table against the golden runs, so a result that moves without ./run figures fails a test.

usage: bench/figures.py [NAME...]
"""
import pathlib
import re
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent
BLOCK = re.compile(r"(<!-- figures: ([a-z_]+) -->\n)(.*?)(<!-- /figures -->)", re.S)


def documents():
    return [ROOT / "README.md"] + sorted((ROOT / "docs").glob("*.md"))


def marked_names():
    names = []
    for doc in documents():
        for m in BLOCK.finditer(doc.read_text()):
            if m.group(2) not in names:
                names.append(m.group(2))
    return names


def main(argv):
    names = argv or marked_names()
    outputs = {}
    for name in names:
        script = ROOT / "bench" / f"{name}.sh"
        if not script.is_file():
            print(f"figures: {name}: no script bench/{name}.sh", file=sys.stderr)
            return 2
        print(f"figures: running bench/{name}.sh", file=sys.stderr)
        run = subprocess.run([str(script)], cwd=ROOT, capture_output=True, text=True)
        if run.returncode != 0:
            print(f"figures: bench/{name}.sh failed (exit {run.returncode}):\n{run.stderr}", file=sys.stderr)
            return 1
        outputs[name] = run.stdout if run.stdout.endswith("\n") else run.stdout + "\n"
    for doc in documents():
        text = doc.read_text()
        new = BLOCK.sub(lambda m: m.group(1) + outputs[m.group(2)] + m.group(4) if m.group(2) in outputs else m.group(0), text)
        if new != text:
            staged = doc.with_name(doc.name + ".figures-tmp")
            staged.write_text(new)
            staged.replace(doc)  # atomic: a reader sees the old file or the new one
            print(f"figures: updated {doc.relative_to(ROOT)}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
