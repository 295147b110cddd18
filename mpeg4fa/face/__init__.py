"""The MPEG-4 face vocabulary: FAPs, FAPU, feature points, visemes, expressions (cited data)."""

from .fapu import ANGLE_UNIT_RAD, Fapu
from .tables import (
    EXPRESSION_FIELDS,
    EXPRESSIONS,
    FAP_BY_BIFS_NAME,
    FAP_BY_NAME,
    FAP_GROUP_SIZES,
    FAPS,
    FAPU_DEFINITIONS,
    FEATURE_POINTS,
    HIGH_LEVEL_FIELDS,
    LR_PAIRS,
    NUM_FAPS,
    VISEME_FIELDS,
    VISEMES,
    Expression,
    FapInfo,
    FapuDefinition,
    FapuKind,
    FeaturePoint,
    HighLevelField,
    Viseme,
    fap,
)

__all__ = [
    "ANGLE_UNIT_RAD", "Fapu", "EXPRESSION_FIELDS", "EXPRESSIONS", "FAP_BY_BIFS_NAME", "FAP_BY_NAME",
    "FAP_GROUP_SIZES", "FAPS",
    "FAPU_DEFINITIONS", "FEATURE_POINTS", "HIGH_LEVEL_FIELDS", "LR_PAIRS", "NUM_FAPS", "VISEME_FIELDS",
    "VISEMES", "Expression", "FapInfo", "FapuDefinition", "FapuKind", "FeaturePoint", "HighLevelField",
    "Viseme", "fap",
]
