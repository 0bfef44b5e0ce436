"""springsat.Params: defaults, keywords, validation, repr, equality, hashing, pickling."""

import ast
import copy
import inspect
import math
import pathlib
import pickle

import pytest

import springsat as ss

PAPER = {
    "gm": 3.986005e14,
    "m1": 10.0,
    "m2": 10.0,
    "k": 0.001,
    "l": 2.0,
    "mu": 0.0,
    "planet_radius": 6_371_000.0,
}


def test_defaults_are_the_paper_example() -> None:
    p = ss.Params()
    assert p.as_dict() == PAPER
    for name, value in PAPER.items():
        assert getattr(p, name) == value
    assert p.total_mass == 20.0
    assert p.reduced_mass == 5.0


def test_keywords_override() -> None:
    p = ss.Params(k=0.07, mu=0.01)
    assert p.k == 0.07
    assert p.mu == 0.01
    assert p.gm == PAPER["gm"]


def test_keywords_only() -> None:
    with pytest.raises(TypeError):
        ss.Params(3.986005e14)  # type: ignore[misc]


def test_repr_round_trips() -> None:
    p = ss.Params(k=0.07, m2=3.5)
    text = repr(p)
    assert text.startswith("Params(gm=")
    assert "k=0.07" in text
    assert eval(text, {"Params": ss.Params}) == p


def test_equality_and_hash() -> None:
    assert ss.Params() == ss.Params()
    assert ss.Params(k=0.07) != ss.Params()
    assert hash(ss.Params()) == hash(ss.Params())
    assert len({ss.Params(), ss.Params(), ss.Params(k=0.07)}) == 2
    assert ss.Params() != "Params()"


def test_replace_validates_and_copies() -> None:
    p = ss.Params()
    q = p.replace(k=0.07, mu=0.5)
    assert (q.k, q.mu) == (0.07, 0.5)
    assert p.k == 0.001
    with pytest.raises(TypeError, match="unexpected keyword argument 'kk'"):
        p.replace(kk=1.0)
    with pytest.raises(ss.InvalidParameterError, match="k"):
        p.replace(k=-1.0)
    with pytest.raises(TypeError, match="`k` must be a real number"):
        p.replace(k="soft")


def test_frozen() -> None:
    p = ss.Params()
    with pytest.raises(AttributeError):
        p.k = 1.0  # type: ignore[misc]


def test_pickle_and_copy() -> None:
    p = ss.Params(k=0.07, mu=0.01)
    assert pickle.loads(pickle.dumps(p)) == p
    assert copy.copy(p) == p
    assert copy.deepcopy(p) == p


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("gm", 0.0),
        ("gm", -1.0),
        ("m1", 0.0),
        ("m2", -2.0),
        ("k", -1e-9),
        ("l", -1.0),
        ("mu", -0.1),
        ("planet_radius", -1.0),
        ("gm", math.nan),
        ("m1", math.inf),
        ("k", -math.inf),
        ("l", math.nan),
        ("mu", math.nan),
        ("planet_radius", math.inf),
    ],
)
def test_invalid_fields_name_the_field(field: str, value: float) -> None:
    with pytest.raises(ss.SpringsatError, match=field) as info:
        ss.Params(**{field: value})
    assert isinstance(info.value, ValueError)
    assert isinstance(info.value, ss.InvalidParameterError)


def test_non_numbers_are_type_errors() -> None:
    with pytest.raises(TypeError):
        ss.Params(k="stiff")  # type: ignore[arg-type]
    with pytest.raises(TypeError):
        ss.Params(k=None)  # type: ignore[arg-type]


def test_integers_accepted() -> None:
    assert ss.Params(m1=3).m1 == 3.0


def test_error_hierarchy() -> None:
    assert issubclass(ss.SpringsatError, ValueError)
    for cls in (
        ss.InvalidParameterError,
        ss.InvalidStateError,
        ss.InvalidSettingError,
        ss.NoEquilibriumError,
        ss.NotConvergedError,
    ):
        assert issubclass(cls, ss.SpringsatError)


# ---- the parameters' table (the core's springsat::params::PARAMETERS) ----

STUB = pathlib.Path(ss.__file__).with_name("_springsat.pyi")


def test_the_table_is_the_papers_example_in_the_fields_order() -> None:
    # PAPER above is the independent statement of the defaults (docs/PHYSICS.md).
    assert list(ss.PARAMETERS) == list(PAPER) == list(ss.Params().as_dict())
    for name, entry in ss.PARAMETERS.items():
        assert entry.name == name
        assert entry.default == PAPER[name] == getattr(ss.Params(), name)
        assert entry.rule in ("positive", "non-negative")
        assert entry.label == f"{name} ({entry.unit})"
    assert {name: e.unit for name, e in ss.PARAMETERS.items()} == {
        "gm": "m^3/s^2",
        "m1": "kg",
        "m2": "kg",
        "k": "kg/s^2",
        "l": "m",
        "mu": "kg/s",
        "planet_radius": "m",
    }
    # The rule is the one the constructor enforces: zero is refused exactly where positive.
    for name, entry in ss.PARAMETERS.items():
        if entry.rule == "positive":
            with pytest.raises(ss.InvalidParameterError, match=f"`{name}`"):
                ss.Params(**{name: 0.0})
        else:
            assert getattr(ss.Params(**{name: 0.0}), name) == 0.0
        with pytest.raises(ss.InvalidParameterError, match=f"`{name}`"):
            ss.Params(**{name: -1.0})


def sentence(entry: ss.Parameter) -> str:
    """The doc sentence of a field: what it is, its unit, its rule."""
    return f"{entry.doc[0].upper()}{entry.doc[1:]}, {entry.unit} ({entry.rule})."


def test_the_native_signature_and_docs_are_the_tables() -> None:
    signature = inspect.signature(ss.Params)
    assert list(signature.parameters) == list(ss.PARAMETERS)
    for name, parameter in signature.parameters.items():
        assert parameter.kind is inspect.Parameter.KEYWORD_ONLY
        assert parameter.default == ss.PARAMETERS[name].default
    doc = ss.Params.__doc__ or ""
    for name, entry in ss.PARAMETERS.items():
        attribute = getattr(ss.Params, name).__doc__ or ""
        assert attribute.split("\n")[0].startswith(sentence(entry)), name
        assert f"- {name}: {sentence(entry)} Default {entry.default!r}." in doc


def stub_class(name: str) -> ast.ClassDef:
    tree = ast.parse(STUB.read_text(encoding="utf-8"))
    return next(n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == name)


def test_the_stub_of_params_is_the_tables() -> None:
    cls = stub_class("Params")
    new = next(n for n in cls.body if isinstance(n, ast.FunctionDef) and n.name == "__new__")
    assert not new.args.args[1:] and new.args.vararg is None and new.args.kwarg is None
    names = [a.arg for a in new.args.kwonlyargs]
    assert names == list(ss.PARAMETERS)
    for arg, default in zip(new.args.kwonlyargs, new.args.kw_defaults):
        assert arg.annotation is not None and ast.unparse(arg.annotation) == "float"
        assert default is not None and ast.literal_eval(default) == ss.PARAMETERS[arg.arg].default
    properties = [
        n.name
        for n in cls.body
        if isinstance(n, ast.FunctionDef)
        and any(ast.unparse(d) == "property" for d in n.decorator_list)
    ]
    assert properties[: len(ss.PARAMETERS)] == list(ss.PARAMETERS)
    # Each field's stub documents it with its sentence.
    for n in cls.body:
        if isinstance(n, ast.FunctionDef) and n.name in ss.PARAMETERS:
            assert ast.get_docstring(n) == sentence(ss.PARAMETERS[n.name]), n.name
