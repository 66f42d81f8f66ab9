"""Both backends keep the contract a Simulation relies on, and provide every primitive the stages
written once in backends/base.py run on (a stage the base class leaves to them raises)."""

import inspect

import pytest

from coffeering.backends import base


def _members(proto):
    return [k for k, v in vars(proto).items() if inspect.isfunction(v) and not k.startswith("__")]


@pytest.mark.parametrize("module,cls", [("cpu", "CPUBackend"), ("cuda", "CUDABackend")])
def test_each_backend_provides_the_contract_and_the_primitives(module, cls):
    import importlib

    klass = getattr(importlib.import_module(f"coffeering.backends.{module}"), cls)
    for name in _members(base.BackendContract):
        assert callable(getattr(klass, name, None)), name
        assert (
            list(inspect.signature(getattr(klass, name)).parameters)[:2]
            == list(inspect.signature(getattr(base.BackendContract, name)).parameters)[:2]
        ), name
    for name in _members(base.Primitives):
        owner = next(c for c in klass.__mro__ if name in vars(c))
        assert owner is not base.Backend, f"{cls} lacks the primitive {name}"
    # the stages written once are not written again
    for stage in ("density", "temperature", "rates", "buffer", "points_sample"):
        assert stage not in vars(klass), f"{cls} repeats the shared stage {stage}"
