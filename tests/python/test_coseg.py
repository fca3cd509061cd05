# SPDX-License-Identifier: GPL-3.0-or-later
"""The Python module against the coseg tool: the same labels, the same
numbers, the same defaults and the same error messages."""
import json
import os
import pathlib
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

import coseg
from conftest import run_tool


def read_seg(path):
    return np.array([int(line) for line in pathlib.Path(path).read_text().split()], dtype=np.int32)


def read_off(path):
    """The exact numbers of a triangle OFF file, as (V, F) arrays."""
    lines = pathlib.Path(path).read_text().split("\n")
    nv, nf = (int(t) for t in lines[1].split()[:2])
    V = np.array([[float(t) for t in line.split()] for line in lines[2:2 + nv]])
    F = np.array([[int(t) for t in line.split()[1:4]] for line in lines[2 + nv:2 + nv + nf]], dtype=np.int32)
    return V, F


def seg_text(labels):
    return "".join(f"{int(label)}\n" for label in labels)


@pytest.fixture(scope="module")
def cli_run(coseg_exe, family, tmp_path_factory):
    """`coseg run` on the demo family: its output folder."""
    out = tmp_path_factory.mktemp("cli-run")
    run_tool(coseg_exe, "-q", "run", family, "-k", 3, "--no-cache", "-o", out)
    return out


def test_labels_equal_coseg_run_byte_for_byte(cli_run, family_meshes):
    labels, report = coseg.cosegment(family_meshes, 3, cache=None)
    assert len(labels) == 4
    for path, mine in zip(family_meshes, labels):
        assert mine.dtype == np.int32 and mine.ndim == 1
        theirs = (cli_run / (pathlib.Path(path).stem + ".seg")).read_text()
        assert seg_text(mine) == theirs, path
    written = json.loads((cli_run / "coseg.json").read_text())
    # The files, and the model with its part names, only where written.
    assert set(report) | {"files", "model", "part_names"} == set(written)
    for key in ("options", "shapes", "cluster_share", "clusters_used", "vanished_clusters", "iterations",
                "restarts", "chosen_restart"):
        assert report[key] == written[key], key


def test_arrays_in_give_the_labels_of_the_files(family_meshes):
    # The demo meshes are triangles, so one label per row of F is one per face.
    from_files, _ = coseg.cosegment(family_meshes, 3, cache=None, restarts=1)
    arrays = [read_off(path) for path in family_meshes]
    from_arrays, report = coseg.cosegment(arrays, 3, cache=None, restarts=1)
    for a, b in zip(from_files, from_arrays):
        np.testing.assert_array_equal(a, b)
    assert [s["name"] for s in report["shapes"]] == ["shape0", "shape1", "shape2", "shape3"]
    # Other dtypes are converted: float32 vertices, int64 faces.
    cast = [(V.astype(np.float32).astype(np.float64), F.astype(np.int64)) for V, F in arrays]
    assert len(coseg.cosegment(cast, 3, cache=None, restarts=1, iterations=0)[0]) == 4


def test_keywords_map_onto_the_flags_with_the_same_defaults(coseg_exe, family_meshes):
    _, report = coseg.cosegment(family_meshes, 3, cache=None, restarts=1, iterations=0)
    defaults = json.loads(run_tool(coseg_exe, "run", "-k", 3, "--restarts", 1, "--iterations", 0, "--no-cache",
                                   "--print-defaults").stdout)
    options = dict(report["options"])
    assert options.pop("threads") == 0
    assert options == defaults
    # Every keyword, off its default, sets the flag of the same name.
    kwargs = dict(seed=5, iterations=1, restarts=1, patches=20, smoothness=8.0, split_merge=0, context=0.25)
    _, report = coseg.cosegment(family_meshes, 3, cache=None, **kwargs)
    flags = ["--seed", 5, "--iterations", 1, "--restarts", 1, "--patches", 20, "--smoothness", 8, "--split-merge", 0,
             "--context", 0.25]
    expected = json.loads(run_tool(coseg_exe, "run", "-k", 3, *flags, "--no-cache", "--print-defaults").stdout)
    options = dict(report["options"])
    options.pop("threads")
    assert options == expected


def test_preset_sets_the_method_and_keywords_given_override_it(coseg_exe, family_meshes):
    # preset="paper" is --preset paper: its options, not the defaults.
    _, report = coseg.cosegment(family_meshes, 3, cache=None, preset="paper", iterations=0)
    paper = json.loads(run_tool(coseg_exe, "run", "-k", 3, "--preset", "paper", "--iterations", 0, "--no-cache",
                                "--print-defaults").stdout)
    options = dict(report["options"])
    options.pop("threads")
    assert options == paper
    assert options["restarts"] == 1 and options["refine"]["split_merge_candidates"] == 0
    # A keyword given overrides the preset, as a flag after --preset does.
    _, report = coseg.cosegment(family_meshes, 3, cache=None, preset="paper", iterations=0, restarts=2, context=0.5)
    expected = json.loads(run_tool(coseg_exe, "run", "-k", 3, "--preset", "paper", "--iterations", 0, "--restarts", 2,
                                   "--context", 0.5, "--no-cache", "--print-defaults").stdout)
    options = dict(report["options"])
    options.pop("threads")
    assert options == expected
    assert options["restarts"] == 2 and options["refine"]["context_weight"] == 0.5
    with pytest.raises(ValueError, match=r"--preset: 'papers' is not a preset \(default, paper\)"):
        coseg.cosegment(family_meshes, 3, cache=None, preset="papers")
    with pytest.raises(ValueError, match=r"^restarts: expected an int, got float$"):
        coseg.cosegment(family_meshes, 3, cache=None, restarts=2.0)
    with pytest.raises(ValueError, match=r"^context: expected a number, got str$"):
        coseg.cosegment(family_meshes, 3, cache=None, context="0.5")


def test_out_writes_what_coseg_run_writes(family_meshes, tmp_path):
    labels, report = coseg.cosegment(family_meshes, 3, cache=None, restarts=1, out=tmp_path / "out", obj=True)
    for path, mine in zip(family_meshes, labels):
        stem = pathlib.Path(path).stem
        np.testing.assert_array_equal(read_seg(tmp_path / "out" / f"{stem}.seg"), mine)
        for ext in (".ply", ".obj", ".mtl"):
            assert (tmp_path / "out" / f"{stem}{ext}").is_file()
    assert json.loads((tmp_path / "out" / "coseg.json").read_text()) == report
    assert (tmp_path / "out" / "model.coseg").is_file()
    assert report["model"] == "model.coseg"


def test_apply_gives_the_labels_of_coseg_apply(coseg_exe, cli_run, family_meshes, tmp_path):
    model = cli_run / "model.coseg"
    run_tool(coseg_exe, "-q", "apply", "--model", model, *family_meshes[:2], "--no-cache", "-o", tmp_path / "cli")
    labels, confidence, report = coseg.apply(model, family_meshes[:2], cache=None, out=tmp_path / "py")
    assert len(labels) == len(confidence) == 2
    for path, mine, conf in zip(family_meshes[:2], labels, confidence):
        stem = pathlib.Path(path).stem
        np.testing.assert_array_equal(read_seg(tmp_path / "cli" / f"{stem}.seg"), mine)
        assert conf.dtype == np.float64 and conf.shape == mine.shape
        assert ((conf >= 0) & (conf <= 1)).all()
    assert [s["name"] for s in report["apply"]["shapes"]] == [pathlib.Path(p).stem for p in family_meshes[:2]]
    assert all(0 <= s["fit"] <= 1 for s in report["apply"]["shapes"])
    # Arrays in give the labels of the files.
    V, F = coseg.load_mesh(family_meshes[0])
    from_arrays, _, _ = coseg.apply(str(model), [(V, F)], cache=None)
    np.testing.assert_array_equal(from_arrays[0], labels[0])
    with pytest.raises(OSError, match="nothing.coseg"):
        coseg.apply(tmp_path / "nothing.coseg", family_meshes[:1])


def test_load_mesh_and_descriptors_match_coseg_describe(coseg_exe, family_meshes, tmp_path):
    V, F = coseg.load_mesh(family_meshes[0])
    assert V.dtype == np.float64 and V.shape[1] == 3
    assert F.dtype == np.int32 and F.shape[1] == 3
    values, names = coseg.descriptors(V, F)
    run_tool(coseg_exe, "-q", "describe", family_meshes[0], "-o", tmp_path / "d.desc")
    lines = (tmp_path / "d.desc").read_text().splitlines()
    assert names == [column.split(":")[0] for column in lines[3].split(",")]
    theirs = np.array([[float(x) for x in row.split(",")] for row in lines[4:]])
    assert values.shape == (F.shape[0], len(names))
    # The arrays are in the file's units, moved into the unit frame again.
    np.testing.assert_allclose(values, theirs, rtol=1e-9, atol=1e-12)
    # A quad is split into two triangles; its area is the sum of theirs.
    (tmp_path / "quad.obj").write_text("v 0 0 0\nv 2 0 0\nv 2 1 0\nv 0 1 0\nf 1 2 3 4\n")
    V, F = coseg.load_mesh(tmp_path / "quad.obj")
    assert F.shape == (2, 3)
    np.testing.assert_allclose(coseg.face_areas(tmp_path / "quad.obj"), [2.0])
    np.testing.assert_allclose(coseg.face_areas((V, F)), [1.0, 1.0])


def read_labeled(path, faces, vocabulary):
    """A Kalogerakis <id>_labels.txt: part name lines, then 1-based faces."""
    truth = np.full(faces, -1, dtype=np.int32)
    lines = pathlib.Path(path).read_text().split("\n")
    for name, members in zip(lines[0::2], lines[1::2]):
        if name not in vocabulary:
            vocabulary.append(name)
        truth[np.array(members.split(), dtype=np.int64) - 1] = vocabulary.index(name)
    return truth


def test_evaluate_gives_the_numbers_of_coseg_eval(coseg_exe, cli_run, family, family_meshes):
    evaluated = run_tool(coseg_exe, "eval", "--gt", family, "--pred", cli_run, "--json").stdout
    theirs = json.loads(evaluated[evaluated.rindex("\n{") + 1:])
    vocabulary = []
    labels, truth, areas, names = [], [], [], []
    for path in family_meshes:
        stem = pathlib.Path(path).stem
        labels.append(read_seg(cli_run / f"{stem}.seg"))
        areas.append(coseg.face_areas(path))
        truth.append(read_labeled(pathlib.Path(family) / f"{stem}_labels.txt", len(labels[-1]), vocabulary))
        names.append(stem)
    mine = coseg.evaluate(labels, truth, areas, meshes=family_meshes, names=names)
    assert theirs.pop("truth_part_names") == vocabulary
    assert mine.pop("truth_part_names") == []
    assert set(mine) == set(theirs)
    for key in theirs:  # one key at a time, to keep a failure's message short
        assert mine[key] == theirs[key], key
    without_geometry = coseg.evaluate(labels, truth, areas)
    assert without_geometry["cut_discrepancy"] is None
    assert without_geometry["accuracy"] == theirs["accuracy"]


def cli_error(coseg_exe, *args):
    result = run_tool(coseg_exe, *args, check=False)
    assert result.returncode != 0
    assert result.stderr.startswith("coseg: ")
    return result.stderr[len("coseg: "):].rstrip("\n")


def test_errors_are_exceptions_with_the_messages_of_the_cli(coseg_exe, family_meshes, tmp_path):
    missing = str(tmp_path / "missing.off")
    with pytest.raises(OSError) as error:
        coseg.load_mesh(missing)
    assert str(error.value) == cli_error(coseg_exe, "describe", missing, "-o", tmp_path / "x.desc")
    (tmp_path / "broken.off").write_text("OFF\n4 2 0\n0 0 0\n1 0 0\n")
    broken = str(tmp_path / "broken.off")
    with pytest.raises(OSError) as error:
        coseg.cosegment([broken, family_meshes[0]], 3)
    assert str(error.value) == cli_error(coseg_exe, "run", broken, family_meshes[0], "-k", 3)
    assert "truncated" in str(error.value)
    with pytest.raises(ValueError) as error:
        coseg.cosegment([family_meshes[0]], 3)
    assert str(error.value) == cli_error(coseg_exe, "run", family_meshes[0], "-k", 3)
    with pytest.raises(ValueError) as error:
        coseg.cosegment(family_meshes, 3, restarts=0)
    assert str(error.value) == "--restarts must be >= 1, got 0"
    V, F = coseg.load_mesh(family_meshes[0])
    with pytest.raises(ValueError, match=r"meshes\[1\]: F must be a #F x 3 array of integers"):
        coseg.cosegment([(V, F), (V, F[:, :2])], 3)
    with pytest.raises(ValueError, match=r"meshes\[1\]: face 0 refers to vertex -1"):
        coseg.cosegment([(V, F), (V, -np.ones_like(F))], 3)
    with pytest.raises(ValueError, match=r"meshes\[0\]: expected a path or a \(V, F\) pair, got int"):
        coseg.cosegment([3, (V, F)], 3)
    with pytest.raises(ValueError, match=r"evaluate: shape 0: labels\[0\] has 2 entries, truth\[0\] 3"):
        coseg.evaluate([np.zeros(2, int)], [np.zeros(3, int)], [np.ones(2)])


def test_ctrl_c_interrupts_a_run_that_leaves_the_gil_free(family_meshes):
    # A child process co-segments with 50 restarts (a minute of work) while a
    # Python thread counts; SIGINT must end the run within seconds.
    script = textwrap.dedent(f"""
        import sys, threading, time
        import coseg
        ticks = 0
        def count():
            global ticks
            while True:
                ticks += 1
                time.sleep(0.01)
        threading.Thread(target=count, daemon=True).start()
        print("started", flush=True)
        start = time.monotonic()
        try:
            coseg.cosegment({family_meshes!r}, 3, restarts=50, cache=None)
            print("finished", flush=True)
        except KeyboardInterrupt:
            print(f"interrupted {{time.monotonic() - start:.3f}} {{ticks}}", flush=True)
    """)
    child = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True, env=os.environ)
    assert child.stdout.readline().strip() == "started"
    time.sleep(2.0)
    sent = time.monotonic()
    child.send_signal(signal.SIGINT)
    out, _ = child.communicate(timeout=60)
    ended = time.monotonic() - sent
    words = out.split()
    assert words[0] == "interrupted", out
    assert ended < 15, f"the run went on {ended:.1f} s after Ctrl-C"
    # The counting thread ran while cosegment worked: about 100 ticks a second.
    assert int(words[2]) > 50, out


def test_version_is_the_tools(coseg_exe):
    assert run_tool(coseg_exe, "--version").stdout.strip() == f"coseg {coseg.__version__} (commit {coseg.__commit__})"
    assert all(part.isdigit() for part in coseg.__version__.split("."))


def test_k_auto_chooses_k_and_records_every_candidate(family_meshes):
    labels, report = coseg.cosegment(family_meshes, "auto:2-4", cache=None, restarts=1, iterations=0)
    choice = report["cluster_count"]
    assert [c["clusters"] for c in choice["candidates"]] == [2, 3, 4]
    assert report["clusters"] == choice["clusters"]
    assert 2 <= report["clusters"] <= 4
    assert max(int(label.max()) for label in labels) < report["clusters"]
    # The same run with the chosen k given: the same labels.
    given, plain = coseg.cosegment(family_meshes, report["clusters"], cache=None, restarts=1, iterations=0)
    assert plain["cluster_count"] is None
    assert all(np.array_equal(a, b) for a, b in zip(labels, given))


@pytest.mark.parametrize("k", ["foo", "auto:5-3", "1", "auto:1-4"])
def test_bad_k_is_refused_by_name(family_meshes, k):
    with pytest.raises(ValueError, match=r"^k = "):
        coseg.cosegment(family_meshes, k, cache=None)


def test_k_of_another_type_is_refused(family_meshes):
    with pytest.raises(ValueError, match="k: expected an int"):
        coseg.cosegment(family_meshes, 3.0, cache=None)


def test_levels_give_the_hierarchy_of_coseg_run(family_meshes):
    labels, report = coseg.cosegment(family_meshes, "3,2", cache=None, restarts=1)
    levels = report["hierarchy"]["levels"]
    parent = report["hierarchy"]["parent"]
    assert levels == [2, 3]
    assert len(parent[0]) == 3 and set(parent[0]) == {0, 1}
    fine, _ = coseg.cosegment(family_meshes, 3, cache=None, restarts=1)
    for a, b in zip(labels, fine):
        np.testing.assert_array_equal(a, b)  # the finest level is the run at its k


def test_labeled_arrays_and_files_give_the_labels_of_coseg_run_labeled(coseg_exe, family, family_meshes, tmp_path):
    # The first goblet's truth as a label file: the guided run of the CLI.
    labels_dir = tmp_path / "labels"
    labels_dir.mkdir()
    first = pathlib.Path(family_meshes[0])
    (labels_dir / (first.stem + "_labels.txt")).write_text((first.parent / (first.stem + "_labels.txt")).read_text())
    out = tmp_path / "out"
    run_tool(coseg_exe, "-q", "run", *family_meshes, "--labeled", labels_dir, "--no-cache", "-o", out)
    written = json.loads((out / "coseg.json").read_text())
    from_file, report = coseg.cosegment(family_meshes, labeled={0: labels_dir / (first.stem + "_labels.txt")}, cache=None)
    for path, mine in zip(family_meshes, from_file):
        assert seg_text(mine) == (out / (pathlib.Path(path).stem + ".seg")).read_text(), path
    assert report["part_names"] == written["part_names"]
    assert [s["fit"] for s in report["guided"]["shapes"]] == [s["fit"] for s in written["guided"]["shapes"]]
    # The same labels as an array, keyed by the path: parts numbered as the file's vocabulary.
    truth = np.full(len(from_file[0]), -1, dtype=np.int32)
    lines = (labels_dir / (first.stem + "_labels.txt")).read_text().split("\n")
    for name, faces in zip(lines[0::2], lines[1::2]):
        truth[[int(f) - 1 for f in faces.split()]] = written["part_names"].index(name)
    from_array, _ = coseg.cosegment(family_meshes, 3, labeled={family_meshes[0]: truth}, cache=None)
    for a, b in zip(from_file, from_array):
        assert np.array_equal(a, b)
    assert np.array_equal(from_array[0], truth)  # labeled faces keep their labels


def test_labeled_refuses_what_the_cli_refuses(family_meshes):
    faces = len(coseg.face_areas(family_meshes[0]))
    with pytest.raises(ValueError, match="-k 3 disagrees with the 1 parts"):
        coseg.cosegment(family_meshes, 3, labeled={0: np.zeros(faces, dtype=np.int32)}, cache=None)
    with pytest.raises(ValueError, match=r"labeled\[1\]: 5 labels, the mesh has"):
        coseg.cosegment(family_meshes, labeled={1: np.zeros(5, dtype=np.int32)}, cache=None)
    with pytest.raises(ValueError, match="names no input shape"):
        coseg.cosegment(family_meshes, labeled={"nowhere.off": np.zeros(5, dtype=np.int32)}, cache=None)
    with pytest.raises(ValueError, match="expected an int or 'auto'"):
        coseg.cosegment(family_meshes, cache=None)
