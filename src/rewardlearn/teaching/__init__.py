"""Teaching and knowing when to stop: demonstration sufficiency and sample-complexity bounds."""

from rewardlearn.teaching.sufficiency import (
    SufficiencyResult,
    abbeel_ng_bound,
    demonstration_sufficiency,
    normalised_evd_by_start,
    syed_schapire_bound,
    value_at_risk,
    var_order_statistic,
)

__all__ = [
    "SufficiencyResult",
    "abbeel_ng_bound",
    "demonstration_sufficiency",
    "normalised_evd_by_start",
    "syed_schapire_bound",
    "value_at_risk",
    "var_order_statistic",
]
