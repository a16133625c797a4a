"""Perception: what the observer reads of the camera images (body parts,
framing, visibility, which trained channel reads a camera)."""
