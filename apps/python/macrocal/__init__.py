"""macrocal: relative calibration of sensor networks, from Python.

The same library as the `macrocal` command line (pybind11, in-process):

    import macrocal
    sim = macrocal.simulate("calamari", seed=5)
    result = macrocal.fit(sim.observations, model="tof", unit="cm",
                          method="joint")
    result.parameters          # DataFrame: device, parameter, value, sigma, ...
    macrocal.apply(result, sim.observations)   # adds a column "calibrated"
    macrocal.compare(sim.observations, model="tof", unit="cm")

Observations come as a pandas DataFrame, a dict of numpy arrays or lists, or
a path to a CSV file, in the columns the model reads (docs/python.md).
Errors are macrocal.Error (macrocal.InputError for bad input), carrying the
library's message.
"""

from . import macrocal_native as _native
from ._api import apply, compare, default_model, faults, fit, models, simulate
from ._errors import Error, InputError
from ._results import FaultResult, FitResult, Simulation

__version__ = _native.__version__


def __getattr__(name):
    # macrocal.report (the HTML report) is imported when first used: it
    # needs matplotlib, which `import macrocal` alone does not.
    if name == "report":
        import importlib
        return importlib.import_module(".report", __name__)
    raise AttributeError(f"module 'macrocal' has no attribute '{name}'")

__all__ = [
    "Error", "FaultResult", "FitResult", "InputError", "Simulation",
    "__version__", "apply", "compare", "default_model", "faults", "fit",
    "models", "simulate",
]
