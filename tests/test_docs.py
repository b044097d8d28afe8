"""The extension tutorial in docs/extending.md runs as written."""

import re
from pathlib import Path

DOCS = Path(__file__).resolve().parent.parent / "docs"


def test_extending_tutorial_code_runs():
    text = (DOCS / "extending.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    assert len(blocks) >= 4
    namespace: dict = {"__name__": "tutorial"}
    exec(compile("\n".join(blocks), str(DOCS / "extending.md"), "exec"), namespace)


def test_every_example_configuration_is_valid():
    from sphfv.core.config import load_config

    examples = sorted((DOCS / "examples").glob("*.toml"))
    assert examples
    for path in examples:
        load_config(path)
