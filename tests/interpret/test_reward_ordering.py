"""The eq. 3.16 checker names exactly the relations the returns break."""

import pytest

from auv_ray.interpret.reward_ordering import check_ordering


def _by_label(checks):
    return {check.label: check for check in checks}


def test_a_well_ordered_reward_holds_everywhere():
    returns = {
        "backwards": [-900.0, -800.0],
        "circle": [-400.0],
        "still": [-350.0],
        "progress": [50.0, 120.0],
        "success": [300.0],
    }
    checks = check_ordering(returns)
    assert checks and all(check.status == "holds" for check in checks)
    labels = _by_label(checks)
    assert labels["R(backwards) < R(success)"].left_value == -800.0
    assert labels["R(circle) ≈ R(still)"].right_value == -350.0


def test_violations_are_named_by_pair():
    returns = {
        "backwards": [-100.0],
        "circle": [-400.0],
        "still": [20.0],  # a positive still return is exploitable
        "progress": [50.0, -5.0],
        "success": [40.0],
    }
    labels = _by_label(check_ordering(returns))
    violated = {label for label, check in labels.items() if check.status == "violated"}
    assert "R(still) < 0" in violated
    assert "R(backwards) < R(circle)" in violated
    assert "0 < R(progress)" in violated  # one progress run has a negative return
    assert "R(progress) < R(success)" in violated  # the best progress run beats success
    assert "R(circle) ≈ R(still)" in violated
    assert labels["R(circle) < 0"].status == "holds"
    assert labels["R(backwards) < 0"].status == "holds"


def test_missing_classes_are_not_checked_but_others_are():
    labels = _by_label(check_ordering({"still": [-10.0], "success": [5.0]}))
    assert labels["R(still) < R(success)"].status == "holds"
    assert labels["R(backwards) < R(circle)"].status == "not checked"
    assert labels["R(circle) ≈ R(still)"].status == "not checked"


@pytest.mark.parametrize("tol, expected", [(0.1, "violated"), (0.5, "holds")])
def test_approximate_equality_uses_the_relative_tolerance(tol, expected):
    labels = _by_label(check_ordering({"circle": [-300.0], "still": [-400.0]}, approx_rel_tol=tol))
    assert labels["R(circle) ≈ R(still)"].status == expected


def test_bad_tolerance_is_rejected():
    with pytest.raises(ValueError, match="approx_rel_tol"):
        check_ordering({}, approx_rel_tol=2.0)
