"""The VSS elements, one per module, each a ``reset()`` and a ``step()`` with its order of effects: airframe,
sensors, turbulence, feel system, gust estimator, model computer, model following, safety trip and servos."""
