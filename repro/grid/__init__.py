"""Grids: the weighted graph of a space (node volumes, symmetric conductances from exact flows of
the control fields), the operator A_a^b on it, its spectrum, and the time steppers of the linear
model."""
