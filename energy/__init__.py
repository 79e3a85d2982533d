"""energy: measured, honestly labelled energy for a block of code or a function call."""
