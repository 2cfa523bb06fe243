"""The airplanes and the air: atmosphere, axes, aircraft data and its compiled equations of motion, trim,
linearization, and the TIFS's aerodynamics and structural and flight-envelope limits (report Sections II to IV)."""
