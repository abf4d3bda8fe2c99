"""docs/python.md: every python block runs, in order, in a fresh folder, and the example makes
its plot."""

import os
import pathlib
import re

from conftest import cli_path


def test_worked_example_runs(source_dir, tmp_path, monkeypatch):
    text = (source_dir / "docs" / "python.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert len(blocks) >= 5
    monkeypatch.chdir(tmp_path)
    # The example calls `labial simulate`: the build's program first on the PATH.
    monkeypatch.setenv("PATH", str(pathlib.Path(cli_path()).parent) + os.pathsep + os.environ["PATH"])
    namespace = {"__name__": "__docs__"}
    for i, block in enumerate(blocks):
        exec(compile(block, f"docs/python.md block {i + 1}", "exec"), namespace)
    png = tmp_path / "labial-python-example" / "sentence.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10000
    assert namespace["job"]["trained"]
