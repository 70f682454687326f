"""mutation/run.py's sample of mutants and its interval (the mutation run itself is `make mutate`)."""

from __future__ import annotations

import random

import pytest
from scipy import stats

from mutation.run import sample_items, selected, wilson


@pytest.mark.parametrize(("k", "n"), [(20, 27), (28, 29), (30, 30), (0, 12), (13, 29), (1, 1)])
def test_wilson_interval_is_scipys(k: int, n: int) -> None:
    ci = stats.binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
    assert wilson(k, n) == pytest.approx((ci.low, ci.high), abs=1e-9)
    assert wilson(0, 0) == (0.0, 1.0)


def _items(n: int) -> list:
    from cosmic_ray.work_item import MutationSpec, WorkItem

    return [WorkItem.single(f"job{i:03d}", MutationSpec("m.py", "core/NumberReplacer", i % 3, (i // 3 + 1, 4),
                                                        (i // 3 + 1, 5))) for i in range(n)]


def test_the_sample_is_seeded_order_free_and_nested() -> None:
    items = _items(40)
    ten = sample_items(items, 10, 0, "src/m.py")
    assert len(ten) == 10 and ten <= {i.job_id for i in items}
    shuffled = items[:]
    random.Random(3).shuffle(shuffled)
    assert sample_items(shuffled, 10, 0, "src/m.py") == ten  # cosmic-ray's order does not matter
    assert ten < sample_items(items, 20, 0, "src/m.py")  # a larger sample holds the smaller
    assert sample_items(items, 10, 1, "src/m.py") != ten and sample_items(items, 10, 0, "src/n.py") != ten
    assert sample_items(items, None, 0, "src/m.py") == sample_items(items, 99, 0, "src/m.py") == {i.job_id for i in items}


def test_the_selective_operator_set() -> None:
    assert selected("core/NumberReplacer") and selected("core/ReplaceBinaryOperator_Add_Sub")
    assert not selected("core/ReplaceBinaryOperator_Add_Mul") and not selected("core/ReplaceBinaryOperator_BitOr_Add")
    assert selected("core/ReplaceComparisonOperator_Lt_LtE") and selected("core/ReplaceComparisonOperator_Lt_GtE")
    assert not selected("core/ReplaceComparisonOperator_Lt_Gt") and not selected("core/RemoveDecorator")
