#!/usr/bin/env python3
"""The README's pipeline table, run as written: its per-stage commands are read from README.md (the
`| step | command | writes |` table under "## The pipeline") and executed in order on one object.

Placeholders are filled in per command (OBJ/, O/, M, G, KG, E, D, L...), optional parts (`[--rig R]`,
`[--verify]`, `[--shake]`) left out. The one addition: render gets `--steps 8 --set
turntable_step_deg=45` (24 views instead of 216), to keep the test small. Rows that need trained weights
or outside data (infer, evaluate, import/export) are not run.

    readme_pipeline_test.py README.md GRASPFORGE WORK_DIR
"""
import json
import os
import re
import shlex
import shutil
import subprocess
import sys

RUN = ["objects", "render", "segment", "fuse", "mesh", "grasps", "sim", "exemplar", "labels", "labels merge",
       "validate-labels"]
SMALL_RENDER = ["--steps", "8", "--set", "turntable_step_deg=45"]


def table_commands(readme):
    """Every backticked `graspforge ...` command of the pipeline table, in order."""
    text = open(readme, encoding="utf-8").read()
    section = text.split("## The pipeline", 1)[1].split("\n## ", 1)[0]
    commands = []
    for line in section.splitlines():
        if not line.startswith("|"):
            continue
        cells = line.split("|")[2:-1]  # the command and writes columns
        for cell in cells:
            # `labels merge ...` is written without the binary's name, after the labels command
            commands += [c if c.startswith("graspforge ") else "graspforge " + c
                         for c in re.findall(r"`((?:graspforge|labels merge) [^`]+)`", cell)]
    return commands


def subcommand(cmd):
    words = cmd.split()
    return " ".join(words[1:3]) if words[1:3] == ["labels", "merge"] else words[1]


def main():
    readme, graspforge, work = sys.argv[1:4]
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    found = {subcommand(c): c for c in reversed(table_commands(readme))}  # the first of each
    missing = [s for s in RUN if s not in found]
    if missing:
        sys.exit("FAIL: README's pipeline table has no command for " + ", ".join(missing))
    obj, o = os.path.join(work, "OBJ"), os.path.join(work, "O")
    mesh_of = {"render": os.path.join(obj, "cracker.ply"), "sim": os.path.join(o, "mesh.ply")}
    for step in RUN:
        cmd = re.sub(r"\s*\[[^\]]*\]", "", found[step])  # optional parts
        words = []
        for w in shlex.split(cmd):
            if w == "graspforge":
                w = graspforge
            elif w == "M":
                w = mesh_of[step]
            elif w == "KG":
                w = str(json.load(open(os.path.join(obj, "cracker.json")))["mass_kg"])
            elif w in {"G": 1, "E": 1, "D": 1, "L...": 1, "sim.json": 1}:
                w = {"G": os.path.join(o, "grasps.json"), "E": os.path.join(o, "exemplar.json"),
                     "D": os.path.join(work, "D"), "L...": os.path.join(o, "labels"),
                     "sim.json": os.path.join(o, "sim.json")}[w]
            elif w.startswith("OBJ/"):
                w = obj + w[3:]
            elif w.startswith("O/"):
                w = o + w[1:]
            words.append(w)
        if step == "render":
            words += SMALL_RENDER
        if step != "labels merge":  # it prints no progress and takes no --quiet
            words.append("--quiet")
        print("$", " ".join(shlex.quote(w) for w in words), flush=True)
        r = subprocess.run(words, capture_output=True, text=True)
        sys.stdout.write(r.stdout)
        if r.returncode != 0:
            sys.exit(f"FAIL: README's `{found[step]}` exited {r.returncode}:\n{r.stderr}")
    labels = json.load(open(os.path.join(o, "labels", "labels.json")))
    if labels["object"] != "cracker":
        sys.exit(f"FAIL: the labels are of '{labels['object']}', not the capture's object 'cracker'")
    print(f"README pipeline: {len(RUN)} commands ran as written")


if __name__ == "__main__":
    main()
