"""Type stubs of the extension module pulsevs._pulsevs (python/*.cc)."""
from typing import Any

import numpy as np
import numpy.typing as npt

class InputError(ValueError): ...

# --- runs (bind_run.cc) ---
class Scenario:
    @property
    def name(self) -> str: ...
    @property
    def path(self) -> str: ...

def load_scenario(path: str, **overrides: Any) -> Scenario: ...

# --- parts (bind_parts.cc) ---

# --- studies (bind_studies.cc) ---
