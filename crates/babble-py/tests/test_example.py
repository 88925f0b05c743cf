"""The example script babbles example-robot-data's UR5, trains and writes its PNG."""
import pathlib
import subprocess
import sys

EXAMPLE = pathlib.Path(__file__).resolve().parents[1] / "examples" / "babble_arm.py"


def test_the_example_babbles_trains_and_plots(tmp_path):
    out = tmp_path / "ur5.png"
    run = subprocess.run([sys.executable, str(EXAMPLE), "--count", "4", "--iterations", "100", "--out", str(out)],
                         capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert "Arm(\"ur5\": 6 joints to `ee_link`): 4 motions (4, 30, 21)" in run.stdout, run.stdout
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
