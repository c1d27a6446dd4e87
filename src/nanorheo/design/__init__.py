"""Parameter design: map a real suspension onto a solver's reduced parameters and back to SI."""
