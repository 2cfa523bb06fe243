"""The data system of report Section VIII: the flight-data recorder's channels, and the reduction of flight
records (spectra, damping, following error, exceedance counts, and what a reduced number may claim)."""
