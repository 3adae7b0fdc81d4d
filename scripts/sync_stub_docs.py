"""Copies the compiled module's docstrings into its stub file, python/mko/_native.pyi, so that
editors and type checkers show the same text as help() (tests/python/test_docs.py checks that
they agree). Idempotent: an existing docstring in the stub is replaced.

usage: python scripts/sync_stub_docs.py   (with mko installed from this checkout)
"""
import ast
import inspect
import pathlib

import mko._native as native

STUB = pathlib.Path(__file__).resolve().parents[1] / "python" / "mko" / "_native.pyi"


def runtime_doc(path):
    obj = native
    for name in path:
        obj = inspect.getattr_static(obj, name) if inspect.isclass(obj) else getattr(obj, name)
    if isinstance(obj, staticmethod):
        obj = obj.__func__
    return inspect.cleandoc(obj.__doc__) if obj.__doc__ else None


def quoted(doc, indent):
    lines = doc.replace('"""', r"\"\"\"").split("\n")
    pad = " " * indent
    body = [lines[0]] + [(pad + l) if l else "" for l in lines[1:]]
    if len(lines) == 1:
        return f'{pad}"""{body[0]}"""'
    return f'{pad}"""' + "\n".join(body) + f'\n{pad}"""'


def edits(nodes, prefix, out):
    for node in nodes:
        if not isinstance(node, (ast.ClassDef, ast.FunctionDef)) or node.name.startswith("_"):
            continue
        path = prefix + [node.name]
        doc = runtime_doc(path)
        first = node.body[0]
        has_doc = isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant) and isinstance(first.value.value, str)
        indent = node.col_offset + 4
        if has_doc:
            # replace the stub's docstring lines
            out.append((first.lineno - 1, first.end_lineno, [quoted(doc, indent)] if doc else []))
        elif doc:
            # `def f(...) -> T: ...` or `class C:`: the docstring goes after the header
            header_end = node.lineno if isinstance(node, ast.ClassDef) else node.end_lineno
            out.append((header_end, header_end, [quoted(doc, indent)]))
        if isinstance(node, ast.ClassDef):
            edits(node.body, path, out)


text = STUB.read_text()
lines = text.split("\n")
todo = []
edits(ast.parse(text).body, [], todo)
for start, end, new in sorted(todo, reverse=True):
    if start == end and lines[start - 1].rstrip().endswith(": ..."):
        lines[start - 1] = lines[start - 1].rstrip()[: -len(" ...")]
    lines[start:end] = new
STUB.write_text("\n".join(lines))
print(f"wrote {STUB}")
