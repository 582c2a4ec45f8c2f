"""ancf_taichi: ANCF thin-plate models of wind-turbine blades (Bayoumy, Nada, Megahed 2013)."""
__version__ = "0.1.0"

from .runtime import install_front_end_hook as _install_front_end_hook

_install_front_end_hook()  # patches Taichi's decorators before "import taichi" runs them (runtime.py)
