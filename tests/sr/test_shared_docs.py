"""The SR estimators' shared docstring entries are filled in, once, word for word."""

import pytest

from symid.sr import ESTIMATORS
from symid.sr.core._docs import ENTRIES, shared_docs


@pytest.mark.parametrize("name", sorted(ESTIMATORS))
def test_no_marker_is_left_in_a_docstring(name):
    assert ".. shared::" not in ESTIMATORS[name].__doc__


def test_sngp_and_mggp_carry_the_same_entries():
    for text in ENTRIES.values():
        assert text in ESTIMATORS["sngp"].__doc__ and text in ESTIMATORS["mggp"].__doc__


def _with_doc(doc):
    return type("Doc", (), {"__doc__": doc})


def test_a_marker_is_replaced_and_an_unknown_one_is_named():
    cls = shared_docs(_with_doc("Intro.\n\n    Parameters\n    ----------\n"
                                "    .. shared:: n_jobs, verbose\n    "))
    assert ENTRIES["n_jobs"] + "\n" + ENTRIES["verbose"] in cls.__doc__
    with pytest.raises(KeyError, match="nonsense"):
        shared_docs(_with_doc("Intro.\n\n    .. shared:: n_jobs, nonsense\n"))
