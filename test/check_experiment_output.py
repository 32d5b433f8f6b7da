#!/usr/bin/env python3
"""Runs sbd_cloth_experiment on tiny meshes and checks that every experiment emits well-formed JSON lines with
the documented fields and counts, that the shapes are written, that a bad argument is refused and that --help prints the usage.
Usage: check_experiment_output.py PATH_TO_sbd_cloth_experiment"""
import json
import os
import subprocess
import sys
import tempfile

COMMON = ["experiment", "model", "n", "vertices", "springs", "max_stretch", "edges_over_10pct", "degenerate",
          "min_area_ratio", "ms_per_step"]
MODELS = ["none", "crossover", "dihedral", "isometric", "adaptive", "lod"]
PRESETS = ["cotton_shirting", "denim"]  # the fabric experiments on two presets keep this test short
CANTILEVER = ["preset", "bending_length", "expected_bending_length", "tip_deflection", "elastica_tip_deflection",
              "length_ratio", "substeps"]
SIZES = [6, 8]
SPECIMENS = 2  # drape_meter specimens (noise seeds) per preset and size


def fail(message):
    print("FAIL: " + message)
    sys.exit(1)


def main():
    binary = sys.argv[1]
    with tempfile.TemporaryDirectory() as out:
        run = subprocess.run([binary, "--n", ",".join(map(str, SIZES)), "--seconds", "0.1", "--json", "--out", out,
                              "--presets", ",".join(PRESETS), "--specimens", str(SPECIMENS)],
                             capture_output=True, text=True, timeout=300)
        if run.returncode != 0:
            fail("exit code %d: %s" % (run.returncode, run.stderr))
        rows = []
        for number, line in enumerate(run.stdout.splitlines(), 1):
            try:
                rows.append(json.loads(line))
            except ValueError as error:
                fail("line %d is not JSON (%s): %s" % (number, error, line))

        def of(experiment):
            return [r for r in rows if r["experiment"] == experiment]

        for row in rows:
            if row["experiment"] == "drape_spread":
                continue
            missing = [key for key in COMMON if key not in row]
            if missing:
                fail("%s row lacks %s" % (row["experiment"], missing))
            if not all(isinstance(row[k], (int, float)) for k in COMMON[2:]):
                fail("non-numeric field in %s" % row)
        expected = {"hang_corner": len(SIZES) * len(MODELS), "drape": len(SIZES) * len(MODELS),
                    "lod_savings": 2 * len(SIZES), "material": 5 * (len(MODELS) - 1), "meshes": 4 * len(MODELS),
                    "drape_spread": len(MODELS), "cantilever": 4 * len(SIZES) * len(PRESETS),
                    "drape_meter": len(SIZES) * len(PRESETS) * SPECIMENS}
        for experiment, count in expected.items():
            if len(of(experiment)) != count:
                fail("%s: %d rows, expected %d" % (experiment, len(of(experiment)), count))
        if sorted({r["model"] for r in of("hang_corner")}) != sorted(MODELS):
            fail("hang_corner models: %s" % {r["model"] for r in of("hang_corner")})
        for row in of("hang_corner"):
            if row["vertices"] != row["n"] ** 2:
                fail("hang_corner n=%d has %d vertices" % (row["n"], row["vertices"]))
            if (row["springs"] == 0) != (row["model"] == "none"):
                fail("hang_corner %s has %d bending constraints" % (row["model"], row["springs"]))
        for row in of("hang_corner") + of("meshes"):
            if "max_stretch_run" not in row or "degenerate_run" not in row:
                fail("%s row without the worst-over-the-run figures: %s" % (row["experiment"], row))
            if row["max_stretch_run"] < row["max_stretch"] - 1e-9:
                fail("%s: worst stretch over the run below the end's: %s" % (row["experiment"], row))
        for row in of("cantilever"):
            missing = [key for key in CANTILEVER if key not in row]
            if missing:
                fail("cantilever row lacks %s: %s" % (missing, row))
            if not (row["tip_deflection"] > 0 and row["elastica_tip_deflection"] > 0 and row["bending_length"] > 0):
                fail("cantilever row with a non-positive length: %s" % row)
        if sorted({r["preset"] for r in of("cantilever")}) != sorted(PRESETS):
            fail("cantilever presets: %s" % {r["preset"] for r in of("cantilever")})
        for row in of("drape_meter"):
            if not 0.0 < row.get("drape_coefficient", -1.0) <= 1.05:
                fail("drape_meter row without a drape coefficient in (0, 1]: %s" % row)
            if not (isinstance(row.get("nodes"), int) and isinstance(row.get("settled"), bool)
                    and 0.0 < row.get("seconds", -1.0) <= 0.1 + 1e-9):
                fail("drape_meter row without nodes / settled / seconds (at most --seconds): %s" % row)
        if sorted({(r["preset"], r["n"], r["specimen"]) for r in of("drape_meter")}) != sorted(
                (p, n, s) for p in PRESETS for n in SIZES for s in range(1, SPECIMENS + 1)):
            fail("drape_meter specimens: %s" % sorted({(r["preset"], r["n"], r["specimen"]) for r in of("drape_meter")}))
        for row in of("drape"):
            if "sag" not in row or "tip_droop" not in row:
                fail("drape row without sag / tip_droop: %s" % row)
        for row in of("lod_savings"):
            if row["model"] == "lod" and not ("shape_rms" in row and "spring_saving" in row):
                fail("lod_savings lod row without shape_rms / spring_saving: %s" % row)
        lod = [r for r in of("lod_savings") if r["model"] == "lod"]
        adaptive = [r for r in of("lod_savings") if r["model"] == "adaptive"]
        for l, a in zip(lod, adaptive):
            if not l["springs"] < a["springs"]:
                fail("lod_savings: lod has %d springs, adaptive %d" % (l["springs"], a["springs"]))
        if sorted({r["mesh"] for r in of("meshes")}) != ["disc.obj", "hexagon_uv.obj", "jittered_25", "quads_25"]:
            fail("meshes: %s" % {r["mesh"] for r in of("meshes")})
        for row in of("meshes"):
            if row["mesh"] in ("jittered_25", "quads_25") and row["vertices"] != 625:
                fail("meshes %s has %d vertices" % (row["mesh"], row["vertices"]))

        shape = os.path.join(out, "hang_corner_lod_n8.obj")
        if not os.path.exists(shape):
            fail("no shape written: %s" % sorted(os.listdir(out))[:5])
        with open(shape) as obj:
            vertices = sum(1 for line in obj if line.startswith("v "))
        if vertices != 64:
            fail("%s has %d vertices" % (shape, vertices))
        with open(shape.replace(".obj", ".stretch")) as stretch:
            if sum(1 for _ in stretch) != 2 * 7 * 7:
                fail("stretch file does not have one line per triangle")

    # The self-collision experiment (not in the default list): fold and crumple, on and off, per size.
    with tempfile.TemporaryDirectory() as out:
        run = subprocess.run([binary, "--experiment", "self_collision", "--n", ",".join(map(str, SIZES)), "--json",
                              "--out", out], capture_output=True, text=True, timeout=300)
        if run.returncode != 0:
            fail("self_collision: exit code %d: %s" % (run.returncode, run.stderr))
        sc_rows = [json.loads(line) for line in run.stdout.splitlines()]
        if len(sc_rows) != 2 * 2 * len(SIZES):
            fail("self_collision: %d rows, expected %d" % (len(sc_rows), 4 * len(SIZES)))
        for row in sc_rows:
            missing = [key for key in COMMON + ["self_collision", "penetrating_vertices", "intersecting_triangle_pairs",
                                                "below_lower_half", "min_layer_gap", "thickness"] if key not in row]
            if missing or row["mesh"] not in ("fold", "crumple"):
                fail("self_collision row lacks %s: %s" % (missing, row))
        if not os.path.exists(os.path.join(out, "self_collision_fold_on_n8.obj")):
            fail("self_collision: no shape written: %s" % sorted(os.listdir(out)))

    bad = subprocess.run([binary, "--experiment", "hang_sideways"], capture_output=True, text=True, timeout=60)
    if bad.returncode != 2 or "unknown experiment 'hang_sideways'" not in bad.stderr:
        fail("bad experiment name: exit %d, %s" % (bad.returncode, bad.stderr))
    bad = subprocess.run([binary, "--presets", "tinfoil"], capture_output=True, text=True, timeout=60)
    if bad.returncode != 2 or "unknown preset 'tinfoil' (presets: cotton_shirting, denim" not in bad.stderr:
        fail("bad preset name: exit %d, %s" % (bad.returncode, bad.stderr))
    usage = subprocess.run([binary, "--help"], capture_output=True, text=True, timeout=60)
    if usage.returncode != 0 or not usage.stdout.startswith("usage: sbd_cloth_experiment [--experiment hang_corner,"):
        fail("--help: exit %d, stdout %r" % (usage.returncode, usage.stdout))
    bad = subprocess.run([binary, "--specimens", "1.5"], capture_output=True, text=True, timeout=60)
    if bad.returncode != 2 or "--specimens needs an integer >= 1" not in bad.stderr:
        fail("bad specimen count: exit %d, %s" % (bad.returncode, bad.stderr))
    print("OK: %d JSON lines, every experiment and field present" % len(rows))


if __name__ == "__main__":
    main()
