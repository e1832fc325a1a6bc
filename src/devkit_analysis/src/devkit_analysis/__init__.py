"""Analysis of DevKit bags: motor currents with and without the Path Filter."""
