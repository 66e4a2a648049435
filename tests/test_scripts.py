"""Model scripts: loading them, their builders' parameters, and errors that name the script's file and line."""

import inspect
import textwrap

import pytest

import exumodal
from exumodal.scripts import build_model, builder_parameters, load_model


def script(tmp_path, text, name="model.py"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


@pytest.mark.parametrize(
    "name, text, message",
    [
        ("notes.txt", "def build(mbs):\n    pass\n", r"'.*notes.txt' is not a Python file \(.py\)"),
        ("syntax.py", "x = 1\ndef build(mbs:\n", r"syntax.py, line 2: SyntaxError: '\(' was never closed"),
        ("raises.py", "import math\nmath.sqrt(-1)\n", r"raises.py, line 2: ValueError: math domain error"),
        ("no_builder.py", "build = 3\n", "does not define its builder build"),
    ],
    ids=["not-python", "syntax-error", "raises-on-import", "no-builder"],
)
def test_load_model_errors(tmp_path, name, text, message):
    with pytest.raises(exumodal.ModelError, match=message):
        load_model(script(tmp_path, text, name))


def test_load_model_of_a_directory_or_a_missing_file(tmp_path):
    with pytest.raises(exumodal.ModelError, match="is a directory, not a Python file"):
        load_model(tmp_path)
    with pytest.raises(exumodal.ModelError, match="does not exist"):
        load_model(tmp_path / "missing.py")


def test_the_original_error_is_the_cause(tmp_path):
    with pytest.raises(exumodal.ModelError) as caught:
        load_model(script(tmp_path, "def build(mbs:\n"))
    assert isinstance(caught.value.__cause__, SyntaxError)


@pytest.mark.parametrize(
    "text, line, message",
    [
        (
            """\
            def build(mbs):
                raise RuntimeError("no\\n\\nsuch part")
            """,
            2,
            "RuntimeError: no [...]",
        ),
        (
            """\
            from exudyn.itemInterface import Node1D, ObjectMass1D

            def build(mbs, m=1.0):
                node = mbs.AddNode(Node1D(referenceCoordinates=[0.0]))
                mbs.AddObject(ObjectMass1D(nodeNumber=node, mass=-m))
            """,
            5,
            "ExudynValueError: parameter ObjectMass1D.mass may not be negative",
        ),
        (
            """\
            from exumodal.models import one_dof

            def build(mbs):
                return one_dof.build(mbs, kp=float("nan"))
            """,
            4,
            "ParameterError: one_dof.build: kp must be finite, got nan",
        ),
    ],
    ids=["raises", "exudyn-rejects", "in-a-module-it-calls"],
)
def test_build_model_names_the_line_of_the_script(tmp_path, mbs, text, line, message):
    """The deepest line of the script itself: where a model in another module is called, that call."""
    path = script(tmp_path, text)
    module = load_model(path)
    with pytest.raises(exumodal.ModelError) as caught:
        build_model(module, mbs)
    first_line = str(caught.value)
    assert "\n" not in first_line
    assert first_line.startswith(f"build: {path}, line {line}: {message}")


def test_build_model_returns_the_builders_handles(tmp_path, mbs):
    module = load_model(script(tmp_path, "def build(mbs, n=1):\n    return mbs.AddNode(__import__('exudyn').itemInterface.NodePointGround()), n\n"))
    node, n = build_model(module, mbs, n=3)
    assert int(node) == 0 and n == 3


@pytest.mark.parametrize(
    "signature, parameters, any_name",
    [
        ("mbs, *, k=100.0, c=0.0", {"k": 100.0, "c": 0.0}, False),
        ("mbs, k=100.0, n=2", {"k": 100.0, "n": 2}, False),
        ("mbs, m, *, k=1.0", {"m": inspect.Parameter.empty, "k": 1.0}, False),
        ("mbs, **parameters", {}, True),
        ("mbs, k=1.0, *args, c=2.0, **rest", {"k": 1.0, "c": 2.0}, True),
    ],
    ids=["keyword-only", "positional-or-keyword", "required", "var-keyword", "all-kinds"],
)
def test_builder_parameters(tmp_path, signature, parameters, any_name):
    module = load_model(script(tmp_path, f"def build({signature}):\n    pass\n"))
    assert builder_parameters(module) == (parameters, any_name)
