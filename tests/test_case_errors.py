"""Bad input: one clear message naming the file, the key and what is allowed; exit code 2."""
import copy
import subprocess
import sys

import pytest
import yaml

from taichi_flap.case import CaseError, load_case
from taichi_flap.cli import main
from conftest import CASES

from taichi_flap.case import insects

BASE = yaml.safe_load((CASES / "hawkmoth_table_4_1_V3.yaml").read_text())
BASE["insect"] = insects.resolve(BASE["insect"])[0]  # the library's hawk moth as a full section (its keys are mutated)


def write_case(tmp_path, mutate):
    data = copy.deepcopy(BASE)
    mutate(data)
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def _set(section, key, value):
    def mutate(d):
        target = d
        for part in section:
            target = target[part]
        target[key] = value
    return mutate


def _delete(section, key):
    def mutate(d):
        target = d
        for part in section:
            target = target[part]
        del target[key]
    return mutate


CASES_BAD = {
    "unknown key": (_set(["kinematics"], "weaving_amplitud_deg", 3.0), "kinematics.weaving_amplitud_deg", "unknown key"),
    "unknown top key": (_set([], "optimize", {}), "optimize", "unknown key"),
    "missing key": (_delete(["kinematics"], "frequency_hz"), "kinematics.frequency_hz", "missing"),
    "missing wing key": (_delete(["insect", "wing"], "span_mm"), "insect.wing.span_mm", "missing"),
    "wrong type": (_set(["kinematics"], "frequency_hz", "fast"), "kinematics.frequency_hz", "must be a number"),
    "negative frequency": (_set(["kinematics"], "frequency_hz", -25.0), "kinematics.frequency_hz", "must be > 0"),
    "K above 1": (_set(["kinematics"], "weaving_shape_K", 1.5), "kinematics.weaving_shape_K", "(0, 1]"),
    "K zero": (_set(["kinematics"], "weaving_shape_K", 0.0), "kinematics.weaving_shape_K", "(0, 1]"),
    "N not 1 or 2": (_set(["kinematics"], "flapping_multiplier_N", 3), "kinematics.flapping_multiplier_N", "one of 1, 2"),
    "zero span": (_set(["insect", "wing"], "span_mm", 0.0), "insect.wing.span_mm", "must be > 0"),
    "bad option": (_set(["model"], "frame_order", "sideways"), "model.frame_order", "one of 'eq_3_21', 'printed'"),
    "unknown option": (_set(["model"], "frame_ordre", "printed"), "model.frame_ordre", "unknown key"),
    "bad shape": (_set(["insect", "wing"], "shape", "round"), "insect.wing.shape", "one of"),
    "bool as number": (_set(["kinematics"], "frequency_hz", True), "kinematics.frequency_hz", "must be a number"),
    "table without data": (_set(["insect", "wing"], "shape", "table"), "insect.wing.chord_table", "missing"),
    "bad resolution": (_set(["resolution"], "time_steps", 2), "resolution.time_steps", "[3, 1000000]"),
}


@pytest.mark.parametrize("name", sorted(CASES_BAD))
def test_bad_case_names_file_key_and_rule(tmp_path, name, capsys):
    mutate, key, allowed = CASES_BAD[name]
    path = write_case(tmp_path, mutate)
    with pytest.raises(CaseError) as err:
        load_case(path)
    msg = str(err.value)
    assert str(path) in msg and f"'{key}'" in msg and allowed in msg, msg
    assert main([str(path), "--out", str(tmp_path / "out")]) == 2
    err_out = capsys.readouterr().err
    assert err_out.startswith("error: ") and key in err_out and "Traceback" not in err_out
    assert not (tmp_path / "out").exists()


def test_missing_file_and_malformed_yaml(tmp_path, capsys):
    assert main([str(tmp_path / "nope.yaml")]) == 2
    assert "nope.yaml: file not found" in capsys.readouterr().err
    bad = tmp_path / "broken.yaml"
    bad.write_text("name: x\nkinematics: [1, 2\n")
    assert main([str(bad)]) == 2
    err = capsys.readouterr().err
    assert "broken.yaml: malformed YAML at line" in err
    top = tmp_path / "list.yaml"
    top.write_text("- 1\n- 2\n")
    assert main([str(top)]) == 2
    assert "top level must be a mapping" in capsys.readouterr().err


def test_yaml_is_read_with_a_safe_loader(tmp_path, capsys):
    evil = tmp_path / "evil.yaml"
    evil.write_text("name: !!python/object/apply:os.system ['echo hacked']\n")
    assert main([str(evil)]) == 2
    assert "malformed YAML" in capsys.readouterr().err


def test_cli_error_has_no_traceback_in_a_real_process(tmp_path):
    path = write_case(tmp_path, _set(["kinematics"], "weaving_shape_K", 2.0))
    proc = subprocess.run([sys.executable, "-m", "taichi_flap", str(path)], capture_output=True, text=True)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr and "kinematics.weaving_shape_K" in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
