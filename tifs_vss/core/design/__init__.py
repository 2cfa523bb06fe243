"""Designing the model-following system: feedforward, gust compensation and feedback gains for a trim condition
from the linearized TIFS (report Sections II.3, II.4, V and VI)."""
