"""Stage reference: the numpy interpreter of the program, its tracer, gradients and
geometry."""
