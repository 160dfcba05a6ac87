"""The type stubs describe the module as it is: every class, method and property of the
compiled module is in drmap/_drmap.pyi with the same parameters, and every one has a
docstring at run time too."""

import ast
import inspect
from pathlib import Path

import drmap
import drmap._drmap as compiled

STUBS = Path(drmap.__file__).with_name("_drmap.pyi")


def stub_classes():
    tree = ast.parse(STUBS.read_text())
    classes = {}
    for node in tree.body:
        if isinstance(node, ast.ClassDef):
            members = {}
            for item in node.body:
                if isinstance(item, ast.FunctionDef):
                    a = item.args
                    names = [x.arg for x in a.posonlyargs + a.args + a.kwonlyargs]
                    members[item.name] = [n for n in names if n != "self"]
            classes[node.name] = members
    return classes


def public(cls):
    return {
        name for name in dir(cls)
        if not name.startswith("_") or name in ("__getitem__", "__len__", "__iter__", "__contains__")
    }


def test_the_stubs_name_every_member_with_its_parameters():
    stubs = stub_classes()
    assert set(stubs) == {"Arm", "Map"}
    for cls in (compiled.Arm, compiled.Map):
        declared = stubs[cls.__name__]
        runtime = public(cls)
        assert runtime <= set(declared), runtime - set(declared)
        for name in runtime:
            member = getattr(cls, name)
            if isinstance(member, property) or type(member).__name__ == "getset_descriptor":
                continue
            try:
                params = [p for p in inspect.signature(member).parameters if p != "self"]
            except ValueError:
                continue
            assert params == declared[name], (cls.__name__, name, params, declared[name])


def test_every_call_is_documented():
    for cls in (compiled.Arm, compiled.Map):
        assert cls.__doc__ and len(cls.__doc__) > 40
        for name in public(cls):
            if not name.startswith("_"):
                assert getattr(cls, name).__doc__, f"{cls.__name__}.{name} has no docstring"
    assert "Dynamic Reconfiguration Manipulability" in drmap.__doc__
    assert "tqdm" in compiled.Arm.map.__doc__ and "KeyboardInterrupt" in compiled.Arm.map.__doc__
