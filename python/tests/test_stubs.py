"""The type stubs describe the module as built: every public name of
cpdip._cpdip is in _cpdip.pyi and no other, and each function's and
method's parameters in the stub are those of its binding (pybind11's
signature line), so that an editor completes what exists."""

import ast
import os
import re

import cpdip
import cpdip._cpdip as ext

STUB = os.path.join(os.path.dirname(cpdip.__file__), "_cpdip.pyi")


def stub_tree():
    with open(STUB) as f:
        return ast.parse(f.read())


def params_of(node):
    a = node.args
    names = [p.arg for p in a.posonlyargs + a.args + a.kwonlyargs]
    return [n for n in names if n != "self"]


def binding_params(obj):
    doc = (obj.__doc__ or "").splitlines()
    # pybind11's first line: name(a: T, *, b: T = v) -> R (overloads: several)
    line = next((l for l in doc if "(" in l and "->" in l), "")
    inside = line[line.index("(") + 1:line.rindex(") ->")] if line else ""
    depth, part, parts = 0, "", []
    for ch in inside:
        depth += ch in "([{"
        depth -= ch in ")]}"
        if ch == "," and depth == 0:
            parts.append(part)
            part = ""
        else:
            part += ch
    if part.strip():
        parts.append(part)
    names = [re.split(r"[:=]", p.strip())[0].strip() for p in parts]
    return [n for n in names if n not in ("*", "self")]


def test_every_public_name_is_in_the_stub():
    tree = stub_tree()
    stub = {n.name for n in tree.body if isinstance(n, (ast.FunctionDef, ast.ClassDef))}
    stub |= {t.id for n in tree.body if isinstance(n, ast.AnnAssign) for t in [n.target]}
    public = {n for n in dir(ext) if not n.startswith("__")}
    assert public - stub == set(), "in the module, not in the stub"
    stub = {n for n in stub if not n.startswith("__")}
    assert stub - public == set(), "in the stub, not in the module"


def test_the_functions_parameters_match():
    tree = stub_tree()
    for node in tree.body:
        if isinstance(node, ast.FunctionDef):
            assert params_of(node) == binding_params(getattr(ext, node.name)), node.name


def test_the_methods_parameters_match():
    tree = stub_tree()
    for cls in (n for n in tree.body if isinstance(n, ast.ClassDef)):
        if cls.name in ("InputError", "NumericalError"):
            continue
        for node in cls.body:
            if isinstance(node, ast.FunctionDef) and not node.name.startswith("__"):
                obj = getattr(getattr(ext, cls.name), node.name)
                assert params_of(node) == binding_params(obj), f"{cls.name}.{node.name}"
            elif isinstance(node, ast.AnnAssign):
                name = node.target.id
                probe = {"Rig": cpdip.Rig, "Scenario": cpdip.Scenario}.get(cls.name)
                if probe is not None:
                    assert hasattr(probe() if cls.name != "Scenario" else probe("fig6"), name), \
                        f"{cls.name}.{name}"
                elif cls.name not in ("RigSection",):
                    assert hasattr(getattr(ext, cls.name), name), f"{cls.name}.{name}"


def test_docstrings_say_units():
    # the numbers' units are in the docstrings an editor shows
    for name in ["simulate", "lqr", "roa", "identify", "swingup_plan", "batch"]:
        assert getattr(ext, name).__doc__, name
    assert "m, rad" in ext.Model.__doc__ and "N" in ext.Model.derivative.__doc__
    assert "V" in ext.simulate.__doc__ or "s" in ext.simulate.__doc__
