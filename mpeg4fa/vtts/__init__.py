"""The end-to-end VTTS encoder and decoder: script -> speech -> converter -> FAP + TTSI streams -> container,
and back along both paths (decoded FAP stream; TTSI + converter)."""

from .params import USER_DATA_KEY, VttsParams

__all__ = ["USER_DATA_KEY", "VttsParams"]
