"""The Python API's help: every public function, class, method and property has a numpydoc
docstring, the stubs carry the same text, and the docstrings' examples run."""

import ast
import doctest
import inspect
import os
import pathlib

import numpy as np
import pytest

import mko
import mko._native as native

STUB = pathlib.Path(mko.__file__).resolve().parent / "_native.pyi"
SECTIONS_OF_CALLABLES = ("Parameters", "Returns", "Raises", "Examples")


def public_members():
    """(qualified name, object, kind) of every public item of the compiled module."""
    for name in mko.__all__:
        obj = getattr(mko, name)
        if getattr(obj, "__module__", "").startswith("mko._errors") or obj is mko.MkoWarning:
            yield name, obj, "exception"
            continue
        if inspect.isclass(obj):
            yield name, obj, "class"
            for attr, value in vars(obj).items():
                if attr.startswith("_"):
                    continue
                kind = "property" if inspect.isdatadescriptor(value) or isinstance(value, property) else "method"
                yield f"{name}.{attr}", getattr(obj, attr) if kind == "method" else value, kind
        else:
            yield name, obj, "function"


def test_every_public_item_has_a_numpydoc_docstring():
    missing = []
    for name, obj, kind in public_members():
        doc = inspect.getdoc(obj) or ""
        if not doc.strip():
            missing.append(f"{name}: no docstring")
            continue
        if kind in ("function", "method"):
            sig = inspect.signature(obj)
            takes = [p for p in sig.parameters if p not in ("self", "slf")]
            needed = [s for s in SECTIONS_OF_CALLABLES if s != "Parameters" or takes]
            if "This method never raises." in doc:
                needed = [s for s in needed if s != "Raises"]
            if name.endswith(("to_csv", "to_mot", "to_html", "write_trc", "save")):  # return None
                needed = [s for s in needed if s != "Returns"]
            for section in needed:
                if f"{section}\n{'-' * len(section)}" not in doc:
                    missing.append(f"{name}: no {section} section")
            for p in takes:
                if p not in doc.split("Returns")[0]:
                    missing.append(f"{name}: parameter {p} not documented")
    assert not missing, "\n".join(missing)


def test_help_of_solve_documents_shapes_units_and_errors():
    text = inspect.getdoc(mko.solve)
    for words in ["shape (frames, markers, 3)", "m (any float dtype", "Raises", "KeyboardInterrupt", ">>> res = mko.solve"]:
        assert words in text, words
    assert inspect.signature(mko.solve).parameters["method"].default == "lm"


def stub_docs():
    """{qualified name: docstring} of the stub file."""
    out = {}

    def walk(nodes, prefix):
        for n in nodes:
            if isinstance(n, (ast.ClassDef, ast.FunctionDef)) and not n.name.startswith("_"):
                out[prefix + n.name] = ast.get_docstring(n)
                if isinstance(n, ast.ClassDef):
                    walk(n.body, prefix + n.name + ".")

    walk(ast.parse(STUB.read_text()).body, "")
    return out


def test_the_stubs_carry_the_modules_docstrings():
    stubs = stub_docs()
    differ = []
    for name, obj, kind in public_members():
        if kind == "exception":
            continue
        runtime = inspect.cleandoc(inspect.getdoc(obj) or "")
        if stubs.get(name) != runtime:
            differ.append(name)
    assert not differ, f"run scripts/sync_stub_docs.py: {differ}"


def test_methods_and_qp_solver_are_typed_as_literals():
    text = STUB.read_text()
    assert 'method: Literal["lm", "sqp"]' in text
    assert 'qp_solver: Literal["active-set", "clarabel", "clarabel-unpolished"]' in text
    assert 'motion: Literal["rom", "throw", "static"]' in text


def test_the_docstring_examples_run(repo, tmp_path):
    model = mko.Model.load(repo / "models/upperlimb67.json")
    syn = mko.synthesize(model, "throw", frames=10, seed=1)
    res = mko.solve(model, syn.trial.positions, syn.trial.marker_names, times=syn.trial.times)
    finder = doctest.DocTestFinder(recurse=False)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    ran = 0
    cwd = os.getcwd()
    os.chdir(repo)
    try:
        for name, obj, kind in public_members():
            doc = inspect.getdoc(obj)
            if not doc or ">>>" not in doc:
                continue
            test = doctest.DocTestParser().get_doctest(doc, {"mko": mko, "np": np, "res": res}, name, None, 0)
            # examples that write files write them in a scratch folder
            for ex in test.examples:
                ex.source = ex.source.replace('"/tmp/', f'"{tmp_path}/')
            runner.run(test)
            ran += 1
    finally:
        os.chdir(cwd)
    assert ran >= 12, ran
    assert runner.failures == 0, f"{runner.failures} example(s) failed (see the output above)"
