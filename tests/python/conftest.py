# SPDX-License-Identifier: GPL-3.0-or-later
"""Fixtures of the Python module's tests: the coseg tool beside the module
(COSEG_EXE, set by ctest), a scratch folder, and a demo family."""
import os
import pathlib
import subprocess

import pytest


@pytest.fixture(scope="session")
def coseg_exe():
    exe = os.environ.get("COSEG_EXE")
    if not exe:
        pytest.fail("COSEG_EXE is not set: run these tests through ctest (make test)")
    return exe


def run_tool(exe, *args, check=True):
    """Runs the coseg tool; returns the CompletedProcess (text)."""
    result = subprocess.run([exe, *map(str, args)], capture_output=True, text=True)
    if check and result.returncode != 0:
        raise AssertionError(f"coseg {' '.join(map(str, args))} exited {result.returncode}: {result.stderr}")
    return result


@pytest.fixture(scope="session")
def family(coseg_exe, tmp_path_factory):
    """Four demo goblets with ground truth (<stem>.off, <stem>_labels.txt)."""
    folder = tmp_path_factory.mktemp("family")
    run_tool(coseg_exe, "-q", "demo", "-n", 4, "--seed", 3, "-o", folder)
    return folder


@pytest.fixture(scope="session")
def family_meshes(family):
    return sorted(str(p) for p in pathlib.Path(family).glob("*.off"))
