"""`cmake --install` puts the module where Debian's python3 finds it under the prefix, with its
stubs, and the installed module reads the prefix's data (share/labial), from any folder."""

import os
import pathlib
import subprocess
import sys

import pytest


def test_installed_module_imports_from_elsewhere(tmp_path):
    build = os.environ.get("LABIAL_BUILD_DIR")
    site = os.environ.get("LABIAL_PYTHON_INSTALL_DIR")
    if not build or not site:
        pytest.skip("LABIAL_BUILD_DIR is not set (CTest sets it)")
    prefix = tmp_path / "prefix"
    subprocess.run(["cmake", "--install", build, "--prefix", prefix], check=True,
                   capture_output=True)
    packages = prefix / site
    assert (packages / "labial.pyi").is_file()
    # /usr/local's site folder is on Debian python3's own path: the same relative folder.
    if str(prefix) != "/usr/local":
        assert any(p.endswith(site) for p in sys.path if p.startswith("/usr/local")), sys.path
    code = ("import ctypes, labial; getenv = ctypes.CDLL(None).getenv; "
            "getenv.restype = ctypes.c_char_p; print(labial.__file__); "
            "print(getenv(b'LABIAL_DATA_DIR').decode()); print(labial.phonemize('bonjour')[1][2])")
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "LABIAL_DATA_DIR")}
    env["PYTHONPATH"] = str(packages)
    out = subprocess.run(["/usr/bin/python3", "-c", code], cwd="/", env=env, check=True,
                         capture_output=True, text=True).stdout.split()
    assert pathlib.Path(out[0]).parent == packages
    assert out[1] == str(prefix / "share" / "labial")
    assert out[2] == "b"
