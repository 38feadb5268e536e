"""Collision geometry: the coal / Pinocchio distance scene and fallback capsules (layer 3)."""
