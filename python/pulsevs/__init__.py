"""pulsevs from Python: pulse-modulated visual servoing (PWM and PFM in fully decoupled PBVS).

Runs (load_scenario, run: summaries, traces and frames as NumPy arrays), studies (sweep,
vary, table: rows as columns, a pandas.DataFrame when pandas is present) and the parts on
their own (Renderer, estimate, DecoupledPbvs, gain tuning, schedules, poses). Bad input
raises pulsevs.InputError, a ValueError, with the CLI's one-line message.
"""
import os as _os

from ._pulsevs import InputError, Scenario, assets_dir, load_scenario  # noqa: F401

try:  # installed (cmake --install): the assets beside the package, unless PULSEVS_ASSETS says
    from ._install import ASSETS as _ASSETS
    from ._pulsevs import _set_assets_root
    _set_assets_root(_os.path.normpath(
        _os.path.join(_os.path.dirname(_os.path.abspath(__file__)), _ASSETS)))
except ImportError:  # the build tree: the source tree's assets
    pass

from ._run import Run, run  # noqa: F401
from ._parts import *  # noqa: F401,F403
from ._studies import *  # noqa: F401,F403
