"""The README's Python examples run as written."""

import re
from pathlib import Path

README = Path(__file__).resolve().parents[2] / "README.md"


def _blocks() -> list[str]:
    return re.findall(r"```python\n(.*?)```", README.read_text(), re.S)


def test_readme_suspension_from_objects_runs(capsys):
    """The object-built suspension: 300 steps; its colloids, started at rest, have taken up
    thermal motion from the solvent (kT = 1: about 0.57 after 300 steps) and its health is
    ok."""
    block = next(b for b in _blocks() if "ColloidSRDIntegrator" in b)
    namespace: dict = {}
    exec(compile(block, "README.md", "exec"), namespace)
    kT, status = capsys.readouterr().out.split()
    assert 0.2 < float(kT) < 1.5
    assert status == "ok"
    assert namespace["sim"].timestep == 300
    assert namespace["colloids"].N == len(namespace["centers"]) > 0
