"""The launcher: start a run's services as processes, watch them, stop them."""
