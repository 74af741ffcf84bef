"""Generators of the model files shipped in ``models/`` (nothing comes from drake_models)."""

from pathlib import Path

MODELS_DIR = Path(__file__).resolve().parents[2] / "models"
