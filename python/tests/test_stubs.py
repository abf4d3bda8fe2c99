"""labial.pyi (the type stubs installed beside the module) names what the module has."""

import ast
import inspect
import pathlib

import labial


def stub_names():
    stub = pathlib.Path(labial.__file__).with_name("labial.pyi")
    tree = ast.parse(stub.read_text())
    names, members = set(), {}
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            names.add(node.name)
        if isinstance(node, ast.ClassDef):
            members[node.name] = {n.name for n in node.body if isinstance(n, ast.FunctionDef)}
        if isinstance(node, ast.AnnAssign):
            names.add(node.target.id)
    return names, members


def test_stubs_cover_the_module():
    names, members = stub_names()
    public = {n for n in dir(labial) if not n.startswith("_")} | {"__version__"}
    assert public <= names, public - names
    for name in public:
        obj = getattr(labial, name)
        if inspect.isclass(obj) and not issubclass(obj, Exception):
            own = {n for n in vars(obj) if not n.startswith("_")}
            assert own <= members[name], (name, own - members[name])
