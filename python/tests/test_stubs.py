"""The type stubs describe the compiled module: same names, same parameters."""

import ast
import inspect
from pathlib import Path

import spair

STUB = Path(spair.__file__).with_name("__init__.pyi")


def stub_tree():
    return ast.parse(STUB.read_text())


def params(fn: ast.FunctionDef):
    a = fn.args
    names = [x.arg for x in a.posonlyargs + a.args + a.kwonlyargs]
    return [n for n in names if n != "self"]


def test_every_public_name_has_a_stub_and_back():
    tree = stub_tree()
    stubbed = {n.name for n in tree.body if isinstance(n, (ast.ClassDef, ast.FunctionDef))}
    public = {n for n in spair.__all__ if not n.startswith("__")}
    assert stubbed == public


def test_stubbed_methods_exist_with_the_same_parameters():
    for node in stub_tree().body:
        if isinstance(node, ast.FunctionDef):
            got = list(inspect.signature(getattr(spair, node.name)).parameters)
            assert got == params(node), node.name
        if not isinstance(node, ast.ClassDef):
            continue
        cls = getattr(spair, node.name)
        for item in node.body:
            if isinstance(item, ast.AnnAssign):
                assert hasattr(cls, item.target.id), f"{node.name}.{item.target.id}"
            if not isinstance(item, ast.FunctionDef) or item.name.startswith("__"):
                continue
            attr = getattr(cls, item.name)
            assert attr is not None, f"{node.name}.{item.name}"
            if callable(attr) and not isinstance(attr, property):
                got = [p for p in inspect.signature(attr).parameters if p != "self"]
                assert got == params(item), f"{node.name}.{item.name}"
