# SPDX-License-Identifier: GPL-3.0-or-later
"""coseg-mpi under mpirun (ctest `mpi_identity`): the same .seg files as the
plain coseg, byte for byte, at 1, 2 and 4 ranks; the other subcommands and
bad input refused with one line. Needs COSEG_EXE, COSEG_MPI_EXE and MPIRUN
(set by ctest); the PSB test needs COSEG_PSB_DIR and skips without it."""
import json
import os
import pathlib
import shutil
import signal
import subprocess
import time

import pytest


def env(name):
    value = os.environ.get(name)
    if not value:
        pytest.fail(f"{name} is not set: run these tests through ctest (make test)")
    return value


def run(args, check=True, timeout=600):
    result = subprocess.run([str(a) for a in args], capture_output=True, text=True, timeout=timeout)
    if check and result.returncode != 0:
        raise AssertionError(f"{' '.join(map(str, args))} exited {result.returncode}: {result.stderr}")
    return result


def mpi(np_, *args, check=True):
    """coseg-mpi under mpirun with `np_` ranks, on loopback only."""
    return run([env("MPIRUN"), "--allow-run-as-root", "--oversubscribe", "--mca", "btl_tcp_if_include", "lo",
                "-np", np_, env("COSEG_MPI_EXE"), *args], check=check)


def coseg(*args, check=True):
    return run([env("COSEG_EXE"), *args], check=check)


def seg_files(folder):
    return {p.name: p.read_bytes() for p in sorted(pathlib.Path(folder).glob("*.seg"))}


@pytest.fixture(scope="module")
def family(tmp_path_factory):
    """Six demo animals (legs, torso, head, tail), meshes and truth."""
    made = tmp_path_factory.mktemp("animals")
    coseg("-q", "demo", "--kind", "animal", "-n", 6, "--seed", 2, "--faces", 3000, "-o", made)
    return made


@pytest.fixture(scope="module")
def plain(family, tmp_path_factory):
    out = tmp_path_factory.mktemp("plain") / "out"
    coseg("-q", "run", family, "-k", 4, "-o", out, "--cache", "")
    return out


@pytest.mark.parametrize("ranks", [1, 2, 4])
def test_run_writes_the_plain_tools_labels_at_any_rank_count(family, plain, tmp_path, ranks):
    out = tmp_path / "out"
    mpi(ranks, "-q", "run", family, "-k", 4, "-o", out, "--cache", "")
    expected = seg_files(plain)
    assert len(expected) == 6
    assert seg_files(out) == expected
    # One output folder, written whole: no staging folder is left beside it.
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]
    assert (out / "coseg.json").is_file() and (out / "model.coseg").is_file()


def test_every_output_file_is_the_plain_tools_at_three_ranks(family, tmp_path):
    # Each rank writes its own shapes' files (it alone keeps their
    # geometry); rank 0 the contact sheet and report from the others' tiles
    # and meshes. All of them equal the plain tool's, timings aside.
    extra = ["--render", "--report", "--obj", "--cache", ""]
    coseg("-q", "--threads", 1, "run", family, "-k", 4, "-o", tmp_path / "plain", *extra)
    mpi(3, "-q", "--threads", 1, "run", family, "-k", 4, "-o", tmp_path / "mpi", *extra)
    plain = sorted(p.name for p in (tmp_path / "plain").iterdir())
    assert sorted(p.name for p in (tmp_path / "mpi").iterdir()) == plain
    assert {"animal_05.ply", "animal_05.obj", "animal_05.png", "contact-sheet.png", "report.html"} <= set(plain)
    for name in plain:
        if name != "coseg.json":
            assert (tmp_path / "mpi" / name).read_bytes() == (tmp_path / "plain" / name).read_bytes(), name
    a = json.loads((tmp_path / "plain" / "coseg.json").read_text())
    b = json.loads((tmp_path / "mpi" / "coseg.json").read_text())
    assert a["shapes"] == b["shapes"] and a["cluster_share"] == b["cluster_share"] and a["files"] == b["files"]


def test_cache_written_by_two_ranks_is_found_at_another_count(family, plain, tmp_path):
    cache = tmp_path / "cache"
    mpi(2, "-q", "run", family, "-k", 4, "-o", tmp_path / "a", "--cache", cache)
    # Each shape's entry, written by the rank that owns it.
    assert len(list(cache.glob("*.desc"))) == 6
    mpi(4, "-q", "run", family, "-k", 4, "-o", tmp_path / "b", "--cache", cache)
    assert seg_files(tmp_path / "b") == seg_files(plain)


def test_guided_run_writes_the_plain_tools_labels(family, tmp_path):
    labeled = tmp_path / "labeled"
    labeled.mkdir()
    shutil.copy(family / "animal_00_labels.txt", labeled)
    coseg("-q", "run", family, "--labeled", labeled, "-o", tmp_path / "plain", "--cache", "")
    mpi(2, "-q", "run", family, "--labeled", labeled, "-o", tmp_path / "mpi", "--cache", "")
    assert seg_files(tmp_path / "mpi") == seg_files(tmp_path / "plain")
    assert (tmp_path / "mpi" / "animal_01.conf").read_bytes() == (tmp_path / "plain" / "animal_01.conf").read_bytes()


def test_apply_writes_the_plain_tools_labels(family, plain, tmp_path):
    coseg("-q", "apply", "--model", plain / "model.coseg", family, "-o", tmp_path / "plain", "--cache", "")
    mpi(2, "-q", "apply", "--model", plain / "model.coseg", family, "-o", tmp_path / "mpi", "--cache", "")
    assert seg_files(tmp_path / "mpi") == seg_files(tmp_path / "plain")


def test_other_subcommands_are_refused_with_one_line(tmp_path):
    for sub in ["demo", "eval", "describe", "render", "label"]:
        r = run([env("COSEG_MPI_EXE"), sub, "--help"], check=False)
        assert r.returncode == 2
        lines = r.stderr.strip().split("\n")
        assert len(lines) == 1 and f"'{sub}'" in lines[0] and "coseg-mpi" in lines[0]


def test_bad_mesh_is_named_and_nothing_is_written(family, tmp_path):
    inputs = tmp_path / "inputs"
    shutil.copytree(family, inputs)
    (inputs / "animal_03.off").write_text("OFF\n3 1 0\n0 0 0\n1 0 0\n")  # cut short
    r = mpi(2, "-q", "run", inputs, "-k", 4, "-o", tmp_path / "out", "--cache", "", check=False)
    assert r.returncode != 0
    assert "animal_03.off" in r.stderr
    assert not (tmp_path / "out").exists()


def test_psb_category_writes_the_plain_tools_labels(tmp_path):
    psb = pathlib.Path(os.environ.get("COSEG_PSB_DIR", ""))
    if not (psb / "Plier" / ".done").is_file():
        pytest.skip(f"no benchmark data in {psb} (needs ../shared/data)")
    meshes = tmp_path / "plier"
    meshes.mkdir()
    for name in ["201", "202", "203", "204", "205", "206"]:
        (meshes / f"{name}.off").symlink_to(psb / "Plier" / f"{name}.off")
    coseg("-q", "run", meshes, "-k", 3, "-o", tmp_path / "plain", "--cache", "")
    mpi(2, "-q", "run", meshes, "-k", 3, "-o", tmp_path / "mpi", "--cache", "")
    assert len(seg_files(tmp_path / "plain")) == 6
    assert seg_files(tmp_path / "mpi") == seg_files(tmp_path / "plain")


def test_automatic_k_writes_the_plain_tools_labels(family, tmp_path):
    coseg("-q", "run", family, "-k", "auto", "-o", tmp_path / "plain", "--cache", "")
    mpi(3, "-q", "run", family, "-k", "auto", "-o", tmp_path / "mpi", "--cache", "")
    assert seg_files(tmp_path / "mpi") == seg_files(tmp_path / "plain")


def test_rank_stats_name_every_rank_and_what_it_received(family, tmp_path):
    stats = tmp_path / "ranks.json"
    mpi(2, "-q", "--rank-stats", stats, "run", family, "-k", 4, "-o", tmp_path / "out", "--cache", "")
    ranks = json.loads(stats.read_text())["ranks"]
    assert [r["rank"] for r in ranks] == [0, 1]
    faces = sum(int(f.read_text().split("\n")[1].split()[1]) for f in pathlib.Path(family).glob("*.off"))
    for r in ranks:
        assert r["peak_rss_mib"] > 0
        # Each refinement pass shares the labels the other rank computed:
        # the faces that changed, far fewer bytes than its shapes' whole
        # labels (4 bytes a face, about half the set's faces a pass).
        labels = r["shares"]["labels"]
        assert labels["calls"] > 0 and labels["bytes_in"] > 0
        assert labels["bytes_in"] < 0.35 * labels["calls"] * 4 * faces / 2


def children(pid):
    """The processes whose parent is `pid`."""
    out = []
    for stat in pathlib.Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            out.append(int(stat.parent.name))
    return sorted(out)


def test_a_killed_rank_ends_the_run_soon_and_nothing_is_written(tmp_path):
    family = tmp_path / "family"
    coseg("-q", "demo", "--kind", "animal", "-n", 16, "--seed", 4, "--faces", 6000, "-o", family)
    out = tmp_path / "out"
    job = subprocess.Popen([env("MPIRUN"), "--allow-run-as-root", "--oversubscribe", "--mca", "btl_tcp_if_include", "lo",
                            "-np", "2", env("COSEG_MPI_EXE"), "-q", "--threads", "1", "run", family, "-k", "4",
                            "-o", out, "--cache", ""], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 30
    ranks = []
    while len(ranks) < 2 and time.monotonic() < deadline:
        ranks = [p for p in children(job.pid) if "coseg-mpi" in pathlib.Path(f"/proc/{p}/cmdline").read_text()]
        time.sleep(0.1)
    assert len(ranks) == 2, "the ranks did not start"
    time.sleep(2)  # into the per-shape stages
    os.kill(ranks[1], signal.SIGKILL)
    killed = time.monotonic()
    _, stderr = job.communicate(timeout=60)
    assert time.monotonic() - killed <= 10
    assert job.returncode != 0
    assert "signal 9" in stderr or "killed" in stderr.lower(), stderr
    assert not out.exists()
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".out")] == []


def test_a_stopped_run_resumes_at_another_rank_count(family, tmp_path):
    coseg("-q", "run", family, "-k", 4, "--restarts", 12, "-o", tmp_path / "plain", "--cache", "")
    out, state = tmp_path / "out", tmp_path / "out.coseg-checkpoint"
    job = subprocess.Popen([env("MPIRUN"), "--allow-run-as-root", "--oversubscribe", "--mca", "btl_tcp_if_include", "lo",
                            "-np", "2", env("COSEG_MPI_EXE"), "-q", "run", family, "-k", "4", "--restarts", "12",
                            "--resume", "-o", out, "--cache", ""], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while not (state / "restart-k4-1.bin").exists() and time.monotonic() < deadline and job.poll() is None:
        time.sleep(0.05)
    job.send_signal(signal.SIGTERM)
    _, stderr = job.communicate(timeout=60)
    assert job.returncode != 0, "the run ended before the signal"
    assert not out.exists()
    assert (state / "restart-k4-0.bin").is_file() and (state / "shape-0.bin").is_file(), stderr
    mpi(3, "-q", "run", family, "-k", 4, "--restarts", 12, "--resume", "-o", out, "--cache", "")
    assert seg_files(out) == seg_files(tmp_path / "plain")
    assert not state.exists()
