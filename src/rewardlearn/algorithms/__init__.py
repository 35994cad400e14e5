"""Learning rewards and policies from demonstrations, one estimator per module.

Every estimator follows scikit-learn habits: settings in ``__init__``, ``fit(mdp, demos)``
returning ``self``, and learned attributes with a trailing underscore (``reward_``,
``weights_``, ``policy_``).
"""

from rewardlearn.algorithms.airl import AIRL
from rewardlearn.algorithms.apprenticeship import Apprenticeship
from rewardlearn.algorithms.bayesian_rex import BayesianREX
from rewardlearn.algorithms.bc import BehavioralCloning
from rewardlearn.algorithms.bio_irl import BIOIRL
from rewardlearn.algorithms.birl import BayesianIRL
from rewardlearn.algorithms.cail import CAIL
from rewardlearn.algorithms.dagger import DAgger
from rewardlearn.algorithms.deep_maxent import DeepMaxEntIRL
from rewardlearn.algorithms.drex import DREX
from rewardlearn.algorithms.gail import GAIL
from rewardlearn.algorithms.ic_gail import ICGAIL
from rewardlearn.algorithms.lp_irl import LPIRL
from rewardlearn.algorithms.maxent import MaxEntIRL, MaxEntObjective, maxent_log_likelihood
from rewardlearn.algorithms.mmp import MaxMarginPlanning
from rewardlearn.algorithms.neural_bc import NeuralBehavioralCloning
from rewardlearn.algorithms.preference_rl import PreferenceRL
from rewardlearn.algorithms.sample_maxent import SampleMaxEntIRL
from rewardlearn.algorithms.ssrr import SSRR
from rewardlearn.algorithms.trex import TREX
from rewardlearn.algorithms.tuned import CARTPOLE_PPO
from rewardlearn.algorithms.two_iwil import TwoIWIL

__all__ = [
    "AIRL",
    "BIOIRL",
    "CAIL",
    "CARTPOLE_PPO",
    "DREX",
    "GAIL",
    "ICGAIL",
    "LPIRL",
    "SSRR",
    "TREX",
    "Apprenticeship",
    "BayesianIRL",
    "BayesianREX",
    "BehavioralCloning",
    "DAgger",
    "DeepMaxEntIRL",
    "MaxEntIRL",
    "MaxEntObjective",
    "MaxMarginPlanning",
    "NeuralBehavioralCloning",
    "PreferenceRL",
    "SampleMaxEntIRL",
    "TwoIWIL",
    "maxent_log_likelihood",
]
