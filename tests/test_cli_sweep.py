"""`rotorgen sweep` with several --param axes (an N-D study) and its up-front size limit (issue 12)."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from rotorgen import sweep
from rotorgen.params import load_case

ROOT = Path(__file__).resolve().parent.parent
PAPER = str(ROOT / "cases" / "paper.toml")


def run(*args):
    return subprocess.run([sys.executable, "-m", "rotorgen.cli", *args], cwd=ROOT, capture_output=True, text=True)


def test_two_axes_write_the_grid_as_strict_json_and_csv(tmp_path):
    p = run("sweep", PAPER, "--param", "rotor.lock_number", "--from", "4", "--to", "6",
            "--param", "rotor.omega", "--from", "35", "--to", "45", "--points", "5", "--out", str(tmp_path))
    assert p.returncode == 0, p.stderr
    doc = json.loads((tmp_path / "sweep.json").read_text(), parse_constant=lambda c: pytest.fail(c))
    assert doc["shape"] == [5, 5] and doc["keys"] == ["rotor.lock_number", "rotor.omega"]
    lr = next(m for m in doc["modes"] if m["label"] == "LR")
    g = sweep.grid(load_case(PAPER), {"rotor.lock_number": np.linspace(4, 6, 5), "rotor.omega": np.linspace(35, 45, 5)})
    assert np.allclose(np.array(lr["re"]) + 1j * np.array(lr["im"]), g.mode("LR"), rtol=0, atol=1e-12)
    rows = (tmp_path / "sweep.csv").read_text().splitlines()
    assert rows[0].startswith("rotor.lock_number,rotor.omega,omega_rad_s,label")
    assert len(rows) == 1 + 25 * sum(g.upper)
    assert "least damped: LR" in p.stdout


@pytest.mark.parametrize("args,what", [
    (("--points", "100001"), "100000"),
    (("--param", "rotor.lock_number", "--from", "3", "--to", "8", "--param", "rotor.omega", "--from", "30",
      "--to", "40", "--points", "400"), "160000 points"),
    (("--param", "rotor.lock_number", "--from", "3", "--to", "8", "--param", "rotor.omega", "--from", "30"),
     "--from and --to"),
])
def test_refused_up_front_exit_2(args, what, tmp_path):
    p = run("sweep", PAPER, *args, "--out", str(tmp_path / "o"))
    assert p.returncode == 2 and what in p.stderr and len(p.stderr.strip().splitlines()) == 1, p.stderr
    assert not (tmp_path / "o").exists()


def test_a_point_without_a_valid_trim_exits_2(tmp_path):
    p = run("sweep", PAPER, "--set", "rotor.collective=0.5", "--set", "rotor.flap_frequency=0.3", "--param",
            "rotor.lock_number", "--from", "1", "--to", "20", "--points", "12", "--out", str(tmp_path / "o"))
    assert p.returncode == 2 and "did not converge" in p.stderr and "rotor.lock_number = " in p.stderr, p.stderr
    assert len(p.stderr.strip().splitlines()) == 1 and not (tmp_path / "o").exists()
