"""Process and machine concerns: the error type, atomic files, devices and threads, signals, workers, memory, faults."""
