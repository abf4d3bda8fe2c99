"""Shared fixtures: the labial command line (LABIAL_CLI, set by CTest) and a small simulated
corpus trained by it, so that every test compares the module with the real program."""

import os
import pathlib
import subprocess

import pytest


def cli_path():
    path = os.environ.get("LABIAL_CLI")
    if not path:
        pytest.skip("LABIAL_CLI is not set (CTest sets it to the build's labial)")
    return path


def run_cli(*args, check=True):
    """Runs `labial ARGS`; returns the CompletedProcess (stdout and stderr as text)."""
    result = subprocess.run([cli_path(), *map(str, args)], capture_output=True, text=True)
    if check and result.returncode != 0:
        raise AssertionError(f"labial {' '.join(map(str, args))} failed:\n{result.stderr}")
    return result


@pytest.fixture(scope="session")
def cli():
    return run_cli


@pytest.fixture(scope="session")
def corpus(tmp_path_factory):
    """`labial simulate --preset tiny --no-render --seed 1`: 8 items of ground-truth tracks."""
    out = tmp_path_factory.mktemp("tiny")
    run_cli("simulate", "--preset", "tiny", "--no-render", "--seed", "1", "--out", out)
    return out


@pytest.fixture(scope="session")
def trained(corpus):
    """The corpus's reference set as `labial train` writes it, and what the command printed."""
    refset = corpus / "speaker.h5"
    result = run_cli("train", corpus / "manifest.yaml", "--out", refset)
    return refset, result.stdout


@pytest.fixture(scope="session")
def refset_path(trained):
    return trained[0]


@pytest.fixture(scope="session")
def source_dir():
    return pathlib.Path(os.environ.get("LABIAL_SOURCE_DIR", pathlib.Path(__file__).parents[2]))


def fresh_phonemize(text, lang="fr"):
    """labial.phonemize(text, lang) in a new interpreter: the first call of a process, as the
    command line makes it (libespeak-ng's timings depend on the calls before; see
    test_phonetics.py)."""
    import json
    import sys

    code = "import json, sys, labial; print(json.dumps(labial.phonemize(sys.argv[1], sys.argv[2])))"
    out = subprocess.run([sys.executable, "-c", code, text, lang], capture_output=True, text=True,
                         check=True).stdout
    return [tuple(p) for p in json.loads(out)]
