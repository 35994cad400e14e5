"""Planning on tabular MDPs, batched over rewards and policies.

Every function here accepts a single reward ``(S,)`` / ``(S, A)`` or a batch ``(n, S)`` /
``(n, S, A)`` and solves the whole batch with one sparse product per backup.
"""

from rewardlearn.planning.evaluation import policy_evaluation
from rewardlearn.planning.occupancy import Occupancy, feature_expectations, occupancy
from rewardlearn.planning.soft import boltzmann_policy, soft_value_iteration, softmax_policy
from rewardlearn.planning.value_iteration import PlanningResult, greedy_policy, value_iteration

__all__ = [
    "Occupancy",
    "PlanningResult",
    "boltzmann_policy",
    "feature_expectations",
    "greedy_policy",
    "occupancy",
    "policy_evaluation",
    "soft_value_iteration",
    "softmax_policy",
    "value_iteration",
]
