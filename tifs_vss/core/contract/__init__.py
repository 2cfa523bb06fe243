"""What every part of the VSS agrees on: units, the validated configuration, the message definitions with their
records, and the patch panel's topics and signals."""
