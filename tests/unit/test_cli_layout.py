"""``arc-rdw layout ...``: output, exit codes, and errors without tracebacks."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from arc_rdw.cli import layout as cli_layout
from arc_rdw.cli import main
from arc_rdw.core.complexity import DEFAULT_SPACING
from arc_rdw.core.layouts import BUILTIN_LAYOUTS, builtin_layout

BOW_TIE = [[1, 1], [3, 3], [3, 1], [1, 3]]


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err
    return code, out, err


def write_layout(tmp_path: Path, capsys: pytest.CaptureFixture[str], name: str) -> Path:
    """Export a built-in to a file, as a user starting a custom layout would."""
    code, out, _ = run(capsys, "layout", "export", name)
    assert code == 0
    path = tmp_path / f"{name}.json"
    path.write_text(out)
    return path


def test_list(capsys: pytest.CaptureFixture[str]) -> None:
    assert run(capsys, "layout", "list") == (0, "".join(f"{n}\n" for n in BUILTIN_LAYOUTS), "")


def test_info_paper_c(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(capsys, "layout", "info", "paper-c")
    assert (code, err) == (0, "")
    lines = out.splitlines()
    assert lines[0] == f"paper-c (digest {builtin_layout('paper-c').digest})"
    rows = {line.split("  ")[0]: line.split() for line in lines if line and line[0] != " "}
    assert rows["boundary"][1:] == ["10", "x", "10", "m", "20", "x", "20", "m"]
    assert rows["free area"][2:] == ["84.00", "m²", "330.50", "m²"]
    assert rows["edges"][1:] == ["16", "46"]
    assert rows["obstacles"][1:] == ["3", "10"]
    assert "0.795 m" in out
    assert "1.011 m" in out
    assert "complexity ratio  0.787" in out
    assert lines[-1] == "validation        valid"


def test_info_spacing_option(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "layout", "info", "paper-a", "--spacing", "1")
    assert code == 0
    assert "C(E) (1 m grid)" in out
    assert "complexity ratio  1.000" in out
    code, _, err = run(capsys, "layout", "info", "paper-a", "--spacing", "-1")
    assert code == 2
    assert "must be a positive number of metres" in err
    code, _, err = run(capsys, "layout", "info", "paper-a", "--spacing", "0.001")
    assert code == 1
    assert err.startswith("arc-rdw: error:")
    assert "use a larger spacing" in err


def test_info_on_an_invalid_layout_lists_every_problem(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = write_layout(tmp_path, capsys, "paper-b")
    doc = json.loads(path.read_text())
    doc["physical"]["obstacles"].append(BOW_TIE)
    doc["virtual_start"] = {"x": -2.5, "y": -2.5, "heading_deg": 90}
    path.write_text(json.dumps(doc))
    code, out, err = run(capsys, "layout", "info", str(path))
    assert (code, out) == (1, "")
    first, second = err.splitlines()
    assert first.startswith("physical.obstacles.4: is not a simple polygon: Self-intersection")
    assert first.endswith(" [self_intersection]")
    assert second == "virtual_start: is inside an obstacle [start_in_obstacle]"


def test_check_an_exported_layout(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = write_layout(tmp_path, capsys, "paper-c")
    code, out, err = run(capsys, "layout", "check", str(path))
    # The export is the normalised document, so it has the built-in's digest.
    assert (code, out, err) == (0, f"OK paper-c (digest {builtin_layout('paper-c').digest})\n", "")


def test_check_reports_problems_on_stderr(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = write_layout(tmp_path, capsys, "paper-a")
    doc = json.loads(path.read_text())
    doc["virtual"]["obstacles"] = [BOW_TIE, [[20, 20], [21, 20], [21, 21]]]
    path.write_text(json.dumps(doc))
    code, out, err = run(capsys, "layout", "check", str(path))
    assert (code, out) == (1, "")
    first, second = err.splitlines()
    assert first.startswith("virtual.obstacles.0: is not a simple polygon: Self-intersection")
    assert first.endswith(" [self_intersection]")
    assert second == "virtual.obstacles.1: is not inside the boundary [outside_boundary]"


@pytest.mark.parametrize(
    ("content", "expected"),
    [
        ('{"name": ', "Invalid JSON"),
        ('{"name": "x"}', "physical: Field required [missing]"),
        (
            '{"name": "x", "physical": {"boundary": [[0, 0], [1, 0], [NaN, 1]]}}',
            "physical.boundary.2.0: Input should be a finite number [finite_number]",
        ),
    ],
)
def test_check_malformed_documents(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], content: str, expected: str
) -> None:
    path = tmp_path / "bad.json"
    path.write_text(content)
    code, out, err = run(capsys, "layout", "check", str(path))
    assert (code, out) == (1, "")
    assert expected in err


def test_unreadable_inputs(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run(capsys, "layout", "check", str(tmp_path / "missing.json"))
    assert code == 1
    assert "No such file or directory [unreadable]" in err
    code, _, err = run(capsys, "layout", "info", "paper-z")
    assert code == 1
    assert err == (
        "file: 'paper-z' is neither a built-in layout (paper-a, paper-b, paper-c) "
        "nor a readable file [unknown_layout]\n"
    )


def test_export_round_trips(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "layout", "export", "paper-b")
    assert code == 0
    assert json.loads(out) == builtin_layout("paper-b").document.model_dump(mode="json")
    assert "      [-11.0, -6.0],\n" in out  # one vertex per line, easy to edit
    code, _, err = run(capsys, "layout", "export", "paper-z")
    assert code == 2
    assert "invalid choice: 'paper-z'" in err


def test_usage_errors(capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run(capsys)
    assert code == 2  # no command: help on stderr
    assert "layout" in err
    assert run(capsys, "layout")[0] == 2
    assert run(capsys, "nonsense")[0] == 2
    code, out, _ = run(capsys, "--help")
    assert code == 0
    assert "layout" in out


def test_console_script() -> None:
    """The installed ``arc-rdw`` entry point really runs ``arc_rdw.cli:main``."""
    script = Path(sys.executable).with_name("arc-rdw")
    exe = str(script) if script.exists() else shutil.which("arc-rdw")
    assert exe, "arc-rdw is not installed (pip install -e .)"
    proc = subprocess.run(
        [exe, "layout", "info", "paper-c"], capture_output=True, text=True, timeout=60, check=False
    )
    assert proc.returncode == 0, proc.stderr
    assert "complexity ratio  0.787" in proc.stdout
    assert proc.stdout.rstrip().endswith("valid")
    assert proc.stderr == ""


def test_the_command_lines_layouts_and_spacing_are_the_engines() -> None:
    assert cli_layout.BUILTIN_LAYOUTS == BUILTIN_LAYOUTS
    assert cli_layout.DEFAULT_SPACING == DEFAULT_SPACING
