"""The README's Python snippet runs as printed (from a scratch folder, the repository's test
URDF path made absolute) and trains: the documented example is not allowed to rot."""
import os
import pathlib
import re

ROOT = pathlib.Path(__file__).resolve().parents[3]


def test_the_readme_python_snippet_runs(tmp_path, capsys):
    text = (ROOT / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert blocks, "the README has a ```python block"
    code = blocks[0].replace('"crates/', f'"{ROOT}/crates/')
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        scope = {}
        exec(compile(code, "README.md", "exec"), scope)
    finally:
        os.chdir(cwd)
    assert scope["y"].shape == (30, 15)
    assert scope["log"]["curve"][-1, 1] < scope["log"]["curve"][0, 1]
    assert (tmp_path / "runs" / "py-model" / "model.safetensors").exists()
    assert "500 " in capsys.readouterr().out, "the progress callback printed"
