"""springsat.Params: defaults, keywords, validation, repr, equality, hashing, pickling."""

import copy
import math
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
