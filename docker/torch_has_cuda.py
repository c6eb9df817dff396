"""Exit 0 when the torch this Python would import is a CUDA build, 1 when it is CPU-only or absent.

Used by docker/Dockerfile.jetson while building. It looks for libtorch_cuda beside the package
instead of importing torch: an image build runs without the GPU driver, and importing a CUDA
torch there can fail for that reason alone.
"""

import importlib.util
import sys
from pathlib import Path


def torch_has_cuda() -> bool:
    """Whether the torch package on sys.path ships its CUDA library (CPU wheels do not)."""
    spec = importlib.util.find_spec("torch")
    if spec is None or spec.origin is None:
        return False
    return any((Path(spec.origin).parent / "lib").glob("libtorch_cuda*.so"))


if __name__ == "__main__":
    sys.exit(0 if torch_has_cuda() else 1)
