"""skysep from Python: the airspace simulator, its reference policies and trained policies.

    import skysep
    env = skysep.parallel_env(observation="rel-fnn")      # PettingZoo Parallel API
    venv = skysep.VectorEnv(64, observation="rel-fnn")    # batched, EnvPool-style
    mvp = skysep.policies.MVP()                           # callable on either
    policy = skysep.load_policy("runs/rt1")               # a trained checkpoint

Errors are Python exceptions with skysep's messages: skysep.Error (a ValueError) for bad
arguments, actions or calls out of order, skysep.CorruptError (an Error) for a damaged file,
FileNotFoundError and OSError for files. See docs/python.md.
"""

from ._core import CorruptError, Error
from . import policies
from .parallel import HAVE_PETTINGZOO, SkysepParallelEnv, parallel_env
from .policies import load_policy
from .spaces import HAVE_GYMNASIUM
from .vector import VectorEnv

__all__ = ["parallel_env", "SkysepParallelEnv", "VectorEnv", "policies", "load_policy", "Error",
           "CorruptError", "HAVE_GYMNASIUM", "HAVE_PETTINGZOO"]
