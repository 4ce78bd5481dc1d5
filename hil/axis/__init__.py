"""The simulated axes: the CMAX FHPP module, its control law, the VPWP valve, the DNCI cylinder and
the compiled integrator; hil.axis.numba_cache keeps their on-disk machine code in step with the
sources (numba alone checks only each function's own file)."""
from hil.axis.numba_cache import refresh as _refresh_numba_cache

_refresh_numba_cache()
