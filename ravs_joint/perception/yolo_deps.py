"""The optional dependencies of the ``yolo`` detector (``pip install ravs-joint[yolo]``), imported
on demand with one-line errors.

Ultralytics (AGPL-3.0) is needed for ``.pt`` models and for training; an ``.onnx`` export runs
with onnxruntime alone. Ultralytics is imported offline: no settings sync, no automatic pip
installs, no online checks (``YOLO_OFFLINE``, ``YOLO_AUTOINSTALL``), unless the environment
already says otherwise.

torchvision: the package index has only the CUDA builds of torchvision 0.28.0 (the release of
torch 2.13); beside the CPU torch its C++ operators do not load and ``import torchvision`` fails
on registering ``torchvision::nms``. Ultralytics imports torchvision but its OBB path never calls
its operators (rotated NMS is its own), so when the operators are missing their two NMS schemas
are declared before torchvision is imported (:func:`_declare_missing_ops`); calling
``torchvision.ops.nms`` then still raises torchvision's own error.
"""

from __future__ import annotations

import importlib
import importlib.util
import os
import sys
from pathlib import Path
from types import ModuleType

from ..errors import ConfigError

INSTALL = "pip install ravs-joint[yolo]"
_TORCHVISION_LIB: list[object] = []   # the torch.library.Library that holds the declared schemas, kept alive


def _missing(what: str, exc: BaseException) -> ConfigError:
    """The one-line error of a missing optional package."""
    return ConfigError(f"--detector yolo: {what} is not installed ({type(exc).__name__}: {str(exc).splitlines()[0][:80]}); "
                       f"{INSTALL}")


def onnxruntime() -> ModuleType:
    """The ``onnxruntime`` module.

    Raises:
        ConfigError: it is not installed.
    """
    try:
        return importlib.import_module("onnxruntime")
    except ImportError as exc:
        raise _missing("onnxruntime (needed for a .onnx model)", exc) from None


def _declare_missing_ops() -> None:
    """Declare ``torchvision::nms`` and ``torchvision::qnms`` when torchvision's C++ library does
    not load with this torch (see the module docstring); nothing when it loads or torchvision
    is already imported or absent."""
    if "torchvision" in sys.modules or _TORCHVISION_LIB:
        return
    spec = importlib.util.find_spec("torchvision")
    if spec is None or spec.origin is None:
        return
    import torch

    libs = sorted(Path(spec.origin).parent.glob("_C*.so")) + sorted(Path(spec.origin).parent.glob("_C*.pyd"))
    if not libs:
        return
    try:
        torch.ops.load_library(str(libs[0]))
        return                                   # a matching build: its operators are registered
    except (OSError, RuntimeError):
        pass
    lib = torch.library.Library("torchvision", "DEF")
    for name in ("nms", "qnms"):
        lib.define(f"{name}(Tensor dets, Tensor scores, float iou_threshold) -> Tensor")
    _TORCHVISION_LIB.append(lib)


def ultralytics() -> ModuleType:
    """The ``ultralytics`` module, imported offline (module docstring).

    Raises:
        ConfigError: ultralytics (or torchvision) is not installed or cannot be imported.
    """
    if "ultralytics" not in sys.modules:
        os.environ.setdefault("YOLO_OFFLINE", "1")
        os.environ.setdefault("YOLO_AUTOINSTALL", "false")
        os.environ.setdefault("YOLO_VERBOSE", "false")
    try:
        importlib.import_module("torch")
        _declare_missing_ops()
        importlib.import_module("torchvision")
        mod = importlib.import_module("ultralytics")
    except ImportError as exc:
        raise _missing("ultralytics (needed for a .pt YOLO model and for training)", exc) from None
    return mod
