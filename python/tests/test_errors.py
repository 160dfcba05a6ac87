"""Bad input raises ValueError with the message the command line prints for the same input;
device failures raise RuntimeError; nothing panics."""

import numpy as np
import pytest

from conftest import REPO, cli_error

import drmap

CONFIGS = REPO / "examples" / "configs.csv"
PANDA_CONFIGS = REPO / "examples" / "panda-configs.csv"
MY_ARM = REPO / "examples" / "my_arm.urdf"


@pytest.fixture
def bad_files(tmp_path):
    toml = tmp_path / "bad.toml"
    toml.write_text(
        'name = "bad"\ngravity = 9.81\n'
        + "[[link]]\nlength = 0.4\nmass = -2.0\ncom = 0.2\ninertia = 0.02\nfriction = 1\n"
        + "[[link]]\nlength = 0.4\nmass = 2.0\ncom = 0.2\ninertia = 0.02\nfriction = 1\n"
    )
    urdf = tmp_path / "bad.urdf"
    urdf.write_text(
        '<robot name="x"><link name="a"/>\n<joint name="j" type="revolute"><parent link="a"/>'
        '<child link="b"/></joint></robot>'
    )
    xml = tmp_path / "broken.urdf"
    xml.write_text("<robot name='x'><link name='a'>")
    return {"toml": toml, "urdf": urdf, "xml": xml, "missing": tmp_path / "missing.toml"}


ARMS = {
    "unknown preset": (lambda f: drmap.Arm.preset("nope"), ["--preset", "nope"]),
    "missing file": (lambda f: drmap.Arm.from_toml(f["missing"]), ["--robot", "{missing}"]),
    "bad toml field": (lambda f: drmap.Arm.from_toml(f["toml"]), ["--robot", "{toml}"]),
    "urdf child missing": (lambda f: drmap.Arm.from_urdf(f["urdf"]), ["--urdf", "{urdf}"]),
    "urdf not xml": (lambda f: drmap.Arm.from_urdf(f["xml"]), ["--urdf", "{xml}"]),
    "toml given as urdf": (lambda f: drmap.Arm.from_urdf(f["toml"]), ["--urdf", "{toml}"]),
    "unknown tip": (lambda f: drmap.Arm.from_urdf(MY_ARM, tip="nope"), ["--urdf", MY_ARM, "--tip", "nope"]),
    "unknown task": (lambda f: drmap.Arm.preset("panda", task="twist"), ["--preset", "panda", "--task", "twist"]),
    "unknown locked joint": (lambda f: drmap.Arm.preset("panda", lock={"nope": 1}), ["--preset", "panda", "--lock", "nope=1"]),
    "urdf options on a planar arm": (lambda f: drmap.Arm.preset("paper", tip="x"), ["--preset", "paper", "--tip", "x"]),
    "negative gravity": (lambda f: drmap.Arm.preset("paper", gravity=-1), ["--preset", "paper", "--gravity", "-1"]),
}


@pytest.mark.parametrize("case", list(ARMS))
def test_bad_arms_and_files_raise_the_clis_value_error(cli, bad_files, case):
    call, args = ARMS[case]
    args = [str(a).format(**bad_files) for a in args]
    want = cli_error(cli, "eval", *args, "--configs", CONFIGS)
    with pytest.raises(ValueError) as e:
        call(bad_files)
    assert str(e.value) == want


PAPER = drmap.Arm.preset("paper")
MAPS = {
    "unknown axis joint": ({"axes": {"q9": (0, 1, 2)}}, ["--axis", "q9=0:1:2"]),
    "not a joint": ({"axes": {"elbow": (0, 1, 2)}}, ["--axis", "elbow=0:1:2"]),
    "unknown set joint": ({"axes": {"q2": (0, 1, 2)}, "set": {"q7": 0}}, ["--axis", "q2=0:1:2", "--set", "q7=0"]),
    "no steps": ({"axes": {"q2": (0, 1, 0)}}, ["--axis", "q2=0:1:0"]),
    "steps not whole": ({"axes": {"q2": (0, 1, 2.5)}}, ["--axis", "q2=0:1:2.5"]),
    "from equals to": ({"axes": {"q2": "1:1:5"}}, ["--axis", "q2=1:1:5"]),
    "two fields": ({"axes": {"q2": (1, 5)}}, ["--axis", "q2=1:5"]),
    "four axes": ({"axes": {f"q{k}": (1, 2, 2) for k in (1, 2, 3, 4)}}, [a for k in (1, 2, 3, 4) for a in ("--axis", f"q{k}=1:2:2")]),
    "expression of a non-axis": ({"axes": {"q2": (1, 2, 5)}, "set": {"q3": "q4"}}, ["--axis", "q2=1:2:5", "--set", "q3=q4"]),
    "non-linear expression": ({"axes": {"q2": (1, 2, 5)}, "set": {"q3": "q2*q2"}}, ["--axis", "q2=1:2:5", "--set", "q3=q2*q2"]),
    "unknown slice": ({"slice": "nope"}, ["--slice", "nope"]),
    "no slice": ({}, []),
    "set with a named slice": ({"slice": "paper", "set": {"q1": 0}}, ["--slice", "paper", "--set", "q1=0"]),
    "unknown index": ({"axes": {"q2": (1, 2, 5)}, "index": "drmx"}, ["--axis", "q2=1:2:5", "--index", "drmx"]),
    "no such link": ({"axes": {"q2": (1, 2, 5)}, "links": 9}, ["--axis", "q2=1:2:5", "--link", "9"]),
    "bad shard": ({"axes": {"q2": (1, 2, 5)}, "shard": (4, 3)}, ["--axis", "q2=1:2:5", "--shard", "4/3"]),
    "shard not K/N": ({"axes": {"q2": (1, 2, 5)}, "shard": "half"}, ["--axis", "q2=1:2:5", "--shard", "half"]),
    "bad scale": ({"axes": {"q2": (1, 2, 5)}, "scale": -1}, ["--axis", "q2=1:2:5", "--scale=-1"]),
    "zero reach direction": ({"axes": {"q2": (1, 2, 5)}, "index": "reach", "reach_dir": (0, 0)}, ["--axis", "q2=1:2:5", "--index", "reach", "--reach-dir", "0,0"]),
}


@pytest.mark.parametrize("case", list(MAPS))
def test_bad_slices_and_options_raise_the_clis_value_error(cli, tmp_path, case):
    kwargs, args = MAPS[case]
    want = cli_error(cli, "map", "--preset", "paper", *args, "--out", tmp_path / "out")
    with pytest.raises(ValueError) as e:
        PAPER.map(**kwargs)
    assert str(e.value) == want
    assert not (tmp_path / "out").exists()


def test_bad_simulations_raise_the_clis_value_error(cli):
    cases = [
        (dict(q0=[1, 2, 3], duration=1, dt=0.01), ["--q0", "1,2,3", "--duration", "1", "--dt", "0.01"]),
        (dict(q0=[0, 90, 0, 0], duration=1, dt=-1), ["--q0", "0,90,0,0", "--duration", "1", "--dt", "-1"]),
        (dict(q0=[0, 90, 0, 0], duration=1, dt=0.01, dir=(0, 1)), ["--q0", "0,90,0,0", "--duration", "1", "--dt", "0.01", "--dir", "0,1"]),
    ]
    for kwargs, args in cases:
        want = cli_error(cli, "simulate", "--preset", "paper", "--policy", "free", *args, "--out", "-")
        with pytest.raises(ValueError) as e:
            PAPER.simulate(**kwargs)
        assert str(e.value) == want
    with pytest.raises(ValueError, match="drm-push"):
        PAPER.simulate([0, 90, 0, 0], duration=0.1, dt=0.01, policy="drm-push", link=7)
    with pytest.raises(ValueError, match="policy 'push'"):
        PAPER.simulate([0, 90, 0, 0], duration=0.1, dt=0.01, policy="push")


def test_wrong_shapes_and_values_raise_value_error():
    for q in [np.zeros((5, 3)), np.zeros(5), 1.0, np.zeros((2, 4, 1))]:
        with pytest.raises(ValueError, match=r"expected \(\.\.\., 4\).*q1, q2, q3, q4"):
            PAPER.eval(q)
    with pytest.raises(ValueError, match="row 1"):
        PAPER.eval([[0, 90, 0, 0], [0, np.nan, 0, 0]])
    with pytest.raises(ValueError):  # ragged: numpy's own ValueError
        PAPER.eval([[0, 90, 0, 0], [0, 90]])
    # a configuration that is not finite is refused, naming the joint
    with pytest.raises(ValueError, match=r"^--q0: q2 \(.*\) = NaN is not a finite number$"):
        PAPER.simulate([0, np.nan, 0, 0], duration=0.1, dt=0.01)
    with pytest.raises(ValueError, match=r"^q: q3 \(.*\) = inf is not a finite number$"):
        PAPER.kinematics([0, 90, np.inf, 0])
    with pytest.raises(ValueError, match="--weights has 2 values"):
        PAPER.eval([0, 90, 0, 0], weights=[1, 2])
    with pytest.raises(ValueError, match="rank 'exact'"):
        PAPER.eval([0, 90, 0, 0], rank="exact")
    with pytest.raises(ValueError, match="backend 'tpu'"):
        PAPER.map({"q2": (1, 2, 3)}, backend="tpu")
    with pytest.raises(ValueError, match="precision 'f16'"):
        PAPER.map({"q2": (1, 2, 3)}, precision="f16")
    with pytest.raises(ValueError, match="axes: expected a dict"):
        PAPER.map([("q2", (1, 2, 3))])


def test_a_missing_gpu_adapter_is_a_runtime_error_with_the_clis_message(cli, tmp_path):
    args = ["--axis", "q2=1:2:5", "--backend", "gpu", "--adapter", "no-such-adapter", "--out", tmp_path / "o"]
    want = cli_error(cli, "map", "--preset", "paper", *args)
    with pytest.raises(RuntimeError) as e:
        PAPER.map({"q2": (1, 2, 5)}, backend="gpu", adapter="no-such-adapter")
    assert want == f"--backend gpu: {e.value}"
    assert "no compatible GPU adapter" in str(e.value)
