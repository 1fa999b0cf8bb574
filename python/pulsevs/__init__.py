"""pulsevs from Python: pulse-modulated visual servoing (PWM and PFM in fully decoupled PBVS).

Runs (load_scenario, run: summaries, traces and frames as NumPy arrays), studies (sweep,
vary, table: rows as columns, a pandas.DataFrame when pandas is present) and the parts on
their own (Renderer, estimate, DecoupledPbvs, gain tuning, schedules, poses). Bad input
raises pulsevs.InputError, a ValueError, with the CLI's one-line message.
"""
from ._pulsevs import InputError, Scenario, load_scenario  # noqa: F401
from ._run import Run, run  # noqa: F401
from ._parts import *  # noqa: F401,F403
from ._studies import *  # noqa: F401,F403
