"""Producer workers: they run experiments and post rows to the gate over HTTP."""
