"""Test configuration: float64, loud broadcasting, headless rendering,
reproducible hypothesis runs."""

import os

os.environ.setdefault("TOON3D_STATIC", "1")
os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
os.environ.setdefault("JAX_PLATFORMS", "cpu")
os.environ.setdefault("MPLBACKEND", "Agg")

import jax  # noqa: E402
import pytest  # noqa: E402
from hypothesis import HealthCheck, settings  # noqa: E402

# Tests run in float64 so that oracle comparisons are tight; float32
# behaviour is tested explicitly where it matters.
jax.config.update("jax_enable_x64", True)
# Silent rank promotion hides shape bugs; make it an error (equinox's habit).
jax.config.update("jax_numpy_rank_promotion", "raise")

settings.register_profile(
    "toon3d", deadline=None, max_examples=60, derandomize=True, print_blob=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.differing_executors])
settings.load_profile("toon3d")

#: The batch shapes every broadcasting property runs over (jaxlie's habit).
BATCH_SHAPES = [(), (1,), (4,), (3, 1, 2, 1)]


@pytest.fixture(params=BATCH_SHAPES, ids=lambda s: "batch" + "x".join(map(str, s)))
def batch_shape(request):
    return request.param
